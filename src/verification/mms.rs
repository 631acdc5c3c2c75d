//! Manufactured-solution cases on the unit cube (docs/verification.md §3): linear elasticity, single-
//! phase Biot, the full two-phase system (Newtonian and Carreau cement with two upscalings),
//! and the implicit-Euler time-convergence study.
//!
//! Every run: `structured_box` n³ on `[0, 1]³`, Dirichlet u, p (and s) from the exact fields on
//! all six faces (`FieldValue::Function`), initial state from the exact fields at t = 0,
//! sources from the independent `manufactured` crate (automatic differentiation of the exact
//! fields through its own copy of the laws), wrapped in [`CachedSources`].
//! Errors: u in FE L2 / H1 (4×4×4 Gauss), p and s in the lumped discrete L2 norm, at t_end.

#![allow(clippy::neg_cmp_op_on_partial_ord)] // gates are written `!(x >= bound)` so that NaN fails them

use super::driver::{
    check_balance, exact_err, run_fixed, solve_steady, timed, BalanceMonitor, CachedSources,
    SourceValues,
};
use super::norms::{displacement_errors, lumped_l2_error};
use super::report::{observed_order, CaseReport, LevelReport};
use crate::assembly::tpm_system::{vertex_field, AssemblyOptions, TpmSystem};
use crate::error::{Error, Result};
use crate::fe::BoxGeometry;
use crate::mesh::structured_box;
use crate::physics::average_viscosity::{AverageViscosity, Variant};
use crate::physics::brooks_corey::BrooksCorey;
use crate::physics::capillary_bundle::CapillaryBundle;
use crate::physics::carreau::Carreau;
use crate::physics::flux_closure::FluidLaw;
use crate::physics::hooke::LameParameters;
use crate::physics::upscaling::Upscaling;
use crate::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem,
};
use manufactured::{
    Biot, Dimension, Elasticity, Exact, Rheology, TimeLaw, TwoPhase, Upscaling as MUp,
};
use serde_json::json;
use std::collections::BTreeMap;
use std::sync::Arc;

type ExactFn = Arc<dyn Fn([f64; 3], f64) -> Exact + Send + Sync>;
type SourceFn = Arc<dyn Fn([f64; 3], f64) -> Result<SourceValues> + Send + Sync>;

/// One manufactured problem as the solver sees it.
#[derive(Clone)]
pub struct MmsSetup {
    /// Physics (coupled single- or two-phase).
    pub physics: Physics,
    /// Material (one id).
    pub material: Material,
    /// Exact fields.
    pub exact: ExactFn,
    /// Sources (momentum, first fluid, second fluid).
    pub source: SourceFn,
    /// Pressure scale for the solver's unknown scaling \[Pa\].
    pub pressure_scale_pa: f64,
    /// Plane-strain fields on an n × n × 1 slab (z faces are rollers).
    pub plane_strain: bool,
}

/// Time discretisation of one run: steady (`dt = ∞`) or fixed steps to `t_end_s`.
#[derive(Debug, Clone, Copy)]
pub enum Stepping {
    /// Steady solve at t = 0.
    Steady,
    /// Fixed implicit-Euler steps.
    Fixed {
        /// Step \[s\].
        dt_s: f64,
        /// Final time \[s\].
        t_end_s: f64,
    },
}

/// Errors of one run at its final time.
#[derive(Debug, Clone)]
pub struct MmsErrors {
    /// ‖u − u_h‖_L2.
    pub u_l2: f64,
    /// |u − u_h|_H1.
    pub u_h1: f64,
    /// Lumped L2 error of p.
    pub p_l2: f64,
    /// Lumped L2 error of s (0 single-phase).
    pub s_l2: f64,
    /// Number of unknowns.
    pub dofs: usize,
    /// Wall time \[s\].
    pub wall_seconds: f64,
    /// Final state (solver layout).
    pub state: Vec<f64>,
    /// Per-step volume balance of every phase (including the manufactured volume sources).
    pub balance: BalanceMonitor,
}

/// The solver's problem of `setup`: Dirichlet u, p (and s) from the exact fields on all six
/// box tags (plane strain: z faces rollers), manufactured sources, exact initial state.
pub fn mms_problem(setup: &MmsSetup) -> Problem {
    let two_phase = matches!(setup.physics.phases, Phases::Two { .. });
    let field_fn = |pick: fn(&Exact) -> f64| -> FieldValue {
        let ex = setup.exact.clone();
        FieldValue::Function(Arc::new(move |x, t| pick(&ex(x, t))))
    };
    type Pick = (Field, fn(&Exact) -> f64);
    let picks: Vec<Pick> = {
        let mut v: Vec<Pick> = vec![
            (Field::Displacement(0), |e| e.u[0]),
            (Field::Displacement(1), |e| e.u[1]),
            (Field::Displacement(2), |e| e.u[2]),
            (Field::Pressure, |e| e.p),
        ];
        if two_phase {
            v.push((Field::Saturation, |e| e.s));
        }
        v
    };
    let mut boundary = Vec::new();
    for tag in crate::mesh::BOX_TAGS {
        // Plane strain on an n × n × 1 slab: the z faces are rollers (u_z = 0, tangential
        // traction and flux zero, as for the z-independent fields).
        let roller = setup.plane_strain && tag.starts_with('z');
        for (field, pick) in &picks {
            if roller && *field != Field::Displacement(2) {
                continue;
            }
            boundary.push(BoundaryCondition::Dirichlet {
                tag: tag.to_string(),
                field: *field,
                value: field_fn(*pick),
            });
        }
    }
    let src = setup.source.clone();
    Problem {
        physics: setup.physics.clone(),
        materials: vec![setup.material],
        boundary,
        sources: Some(Arc::new(CachedSources::new(move |x, t| src(x, t)))),
        initial: InitialState {
            pressure: field_fn(|e| e.p),
            saturation: field_fn(|e| e.s),
            displacement: [
                field_fn(|e| e.u[0]),
                field_fn(|e| e.u[1]),
                field_fn(|e| e.u[2]),
            ],
        },
        pressure_scale_pa: setup.pressure_scale_pa,
    }
}

/// Run `setup` on the n³ unit cube with `stepping`.
pub fn run_mms(setup: &MmsSetup, n: usize, stepping: Stepping) -> Result<MmsErrors> {
    run_mms_on(setup, structured_box([n, n, n], [1.0, 1.0, 1.0])?, stepping)
}

/// Run `setup` on `mesh` (inside the unit cube; all six box tags Dirichlet) with `stepping`.
pub fn run_mms_on(
    setup: &MmsSetup,
    mesh: crate::mesh::HexMesh,
    stepping: Stepping,
) -> Result<MmsErrors> {
    run_mms_with(setup, mesh, stepping, AssemblyOptions::default())
}

/// [`run_mms_on`] with assembly `options` (e.g. the pressure stabilisation).
pub fn run_mms_with(
    setup: &MmsSetup,
    mesh: crate::mesh::HexMesh,
    stepping: Stepping,
    options: AssemblyOptions,
) -> Result<MmsErrors> {
    let n = mesh.cells.len();
    let geom = BoxGeometry::new(&mesh)?;
    let two_phase = matches!(setup.physics.phases, Phases::Two { .. });
    let problem = mms_problem(setup);
    let n_phases = if two_phase { 2 } else { 1 };
    let mut balance = BalanceMonitor::default();
    let (x, wall) = timed(|| {
        let mut sys = TpmSystem::new(&mesh, &geom, &problem, options)?;
        let mut x = sys.initial_state();
        let t_end = match stepping {
            Stepping::Steady => {
                solve_steady(&mut sys, &mut x, 0.0)?;
                // Newton's last evaluation is at the returned state: the rates are its rates.
                balance.record(&sys, n_phases);
                0.0
            }
            Stepping::Fixed { dt_s, t_end_s } => {
                run_fixed(&mut sys, &mut x, 0.0, t_end_s, dt_s, |s, _, _| {
                    balance.record(s, n_phases);
                    Ok(())
                })?;
                t_end_s
            }
        };
        Ok((x, sys.dofs, t_end))
    })?;
    let (x, dofs, t_end) = x;
    let ex = &setup.exact;
    let ue = displacement_errors(&mesh, &dofs, &x, |p| {
        let e = ex(p, t_end);
        (e.u, e.grad_u)
    })?;
    let p = vertex_field(&dofs, &x, Field::Pressure).expect("pressure unknown");
    let p_l2 = lumped_l2_error(&mesh, &geom, &p, |q| ex(q, t_end).p);
    let s_l2 = match vertex_field(&dofs, &x, Field::Saturation) {
        Some(s) => lumped_l2_error(&mesh, &geom, &s, |q| ex(q, t_end).s),
        None => 0.0,
    };
    if ![ue.l2, ue.h1, p_l2, s_l2].iter().all(|v| v.is_finite()) {
        return Err(Error::numerical(
            "MMS",
            format!("non-finite error on a mesh of {n} cells"),
        ));
    }
    Ok(MmsErrors {
        u_l2: ue.l2,
        u_h1: ue.h1,
        p_l2,
        s_l2,
        dofs: dofs.len(),
        wall_seconds: wall,
        state: x,
        balance,
    })
}

fn case_dim_is_plane(d: &Dimension) -> bool {
    *d == Dimension::PlaneStrain
}

fn single_phase(mechanics: Mechanics, mu_fluid: f64) -> Result<Physics> {
    Ok(Physics {
        mechanics,
        phases: Phases::Single {
            fluid: FluidLaw::newtonian(mu_fluid)?,
        },
    })
}

/// Elasticity setup: μ_L = 1 Pa, λ_L = 2 Pa, amplitudes (0.01, 0.02, 0.03) m, p ≡ 0 (Dirichlet
/// p = 0 on ∂Ω, no fluid source, steady: the deformation-rate term vanishes with dt = ∞).
pub fn elasticity_setup() -> Result<MmsSetup> {
    let case = Elasticity::reference(1.0, 2.0);
    case.validate().map_err(exact_err)?;
    Ok(MmsSetup {
        physics: single_phase(Mechanics::Coupled, 1.0)?,
        material: Material {
            permeability_m2: 1.0,
            porosity: 0.5,
            lame: LameParameters::new(case.mu_l_pa, case.lambda_l_pa)?,
        },
        exact: Arc::new(move |x, t| case.exact(x, t)),
        source: Arc::new(move |x, t| Ok((case.source(x, t).f_u, 0.0, 0.0))),
        pressure_scale_pa: 0.1,
        plane_strain: false,
    })
}

/// Biot setup: all moduli, K, μ and scales 1 ([`Biot::unit`]), 3D fields, time law `law`.
pub fn biot_setup(law: TimeLaw) -> Result<MmsSetup> {
    let case = Biot::unit(Dimension::Three, law);
    case.validate().map_err(exact_err)?;
    Ok(MmsSetup {
        physics: single_phase(Mechanics::Coupled, case.mu_fluid_pa_s)?,
        material: Material {
            permeability_m2: case.permeability_m2,
            porosity: 0.5,
            lame: LameParameters::new(case.mu_l_pa, case.lambda_l_pa)?,
        },
        exact: Arc::new(move |x, t| case.exact(x, t)),
        source: Arc::new(move |x, t| {
            let s = case.source(x, t);
            Ok((s.f_u, s.f_p, 0.0))
        }),
        pressure_scale_pa: case.p_scale_pa,
        plane_strain: case_dim_is_plane(&case.dimension),
    })
}

/// Cement rheology of the two-phase MMS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CementModel {
    /// Newtonian μ_C = 10 Pa s (docs/verification.md §3.2).
    Newtonian,
    /// Carreau cement, capillary bundle C = 6.0 (Cannella).
    Cannella,
    /// Carreau cement, average viscosity variant A with R_char = [`R_CHAR_M`].
    AverageViscosityA,
}

impl CementModel {
    /// Key used in error names.
    pub fn key(&self) -> &'static str {
        match self {
            CementModel::Newtonian => "newtonian",
            CementModel::Cannella => "cannella",
            CementModel::AverageViscosityA => "average_viscosity_a",
        }
    }
}

/// Carreau cement of the two-phase MMS: μ_0 = 10 Pa s, μ_∞ = 0.5 Pa s, λ = 1 s, n = 0.5. With
/// the docs/verification.md §3.2 fields (|∇p| up to π√3 Pa/m at t = 1, K = 1 m²) the Darcy-scale viscosity drops to
/// about μ_0/3 (capillary bundle) — strongly shear-thinning, so the closure is exercised.
pub const CARREAU_MU0_PA_S: f64 = 10.0;
/// μ_∞ of the MMS cement \[Pa s\].
pub const CARREAU_MU_INF_PA_S: f64 = 0.5;
/// λ of the MMS cement \[s\].
pub const CARREAU_LAMBDA_S: f64 = 1.0;
/// n of the MMS cement \[-\].
pub const CARREAU_N: f64 = 0.5;
/// Characteristic pore radius of the average-viscosity model in the MMS \[m\] (unit-cube scale:
/// wall shear rate 4|w|/R ≈ 10–100 s⁻¹, in the shear-thinning range with λ = 1 s).
pub const R_CHAR_M: f64 = 0.1;

/// Two-phase setup: docs/verification.md §3.2 parameters (λ_L = μ_L = K = 1, μ_M = 1, n^F = 0.8,
/// λ_bc = 2) in 3D, cement per `model`, time law `law`.
pub fn two_phase_setup(model: CementModel, law: TimeLaw) -> Result<MmsSetup> {
    two_phase_setup_dim(model, law, Dimension::Three)
}

/// [`two_phase_setup`] with the fields of `dim` (plane strain: z-independent, u_z = 0).
pub fn two_phase_setup_dim(model: CementModel, law: TimeLaw, dim: Dimension) -> Result<MmsSetup> {
    let mut case = TwoPhase::spec_6_2(dim, law);
    let m_law = manufactured::laws::carreau::Carreau {
        mu_0_pa_s: CARREAU_MU0_PA_S,
        mu_inf_pa_s: CARREAU_MU_INF_PA_S,
        lambda_s: CARREAU_LAMBDA_S,
        n: CARREAU_N,
    };
    let v_law = Carreau::new(
        CARREAU_MU0_PA_S,
        CARREAU_MU_INF_PA_S,
        CARREAU_LAMBDA_S,
        CARREAU_N,
    )?;
    let cement = match model {
        CementModel::Newtonian => FluidLaw::newtonian(10.0)?,
        CementModel::Cannella => {
            case.cement = Rheology::Carreau {
                law: m_law,
                upscaling: MUp::Cannella,
            };
            let up: Arc<dyn Upscaling> = Arc::new(CapillaryBundle::cannella());
            FluidLaw::new(v_law, Some(up))?
        }
        CementModel::AverageViscosityA => {
            case.cement = Rheology::Carreau {
                law: m_law,
                upscaling: MUp::AverageViscosity {
                    char_radius_m: R_CHAR_M,
                },
            };
            let up: Arc<dyn Upscaling> = Arc::new(AverageViscosity::new(R_CHAR_M, Variant::A)?);
            FluidLaw::new(v_law, Some(up))?
        }
    };
    case.validate().map_err(exact_err)?;
    Ok(MmsSetup {
        physics: Physics {
            mechanics: Mechanics::Coupled,
            phases: Phases::Two {
                cement,
                marrow: FluidLaw::newtonian(1.0)?,
                relative_permeability: BrooksCorey::new(case.lambda_bc)?,
            },
        },
        material: Material {
            permeability_m2: case.permeability_m2,
            porosity: case.porosity,
            lame: LameParameters::new(case.mu_l_pa, case.lambda_l_pa)?,
        },
        exact: Arc::new(move |x, t| case.exact(x, t)),
        source: Arc::new(move |x, t| {
            let s = case.source(x, t).map_err(exact_err)?;
            Ok((s.f_u, s.f_cement, s.f_marrow))
        }),
        pressure_scale_pa: case.p_scale_pa,
        plane_strain: case_dim_is_plane(&case.dimension),
    })
}

/// Smallest μ_C/μ_0 of the exact solution at t over a 9³ grid of the unit cube (how strongly
/// the manufactured cement is shear-thinning).
pub fn min_viscosity_ratio(model: CementModel, t: f64) -> Result<f64> {
    let mut case = TwoPhase::spec_6_2(Dimension::PlaneStrain, TimeLaw::Linear);
    let m_law = manufactured::laws::carreau::Carreau {
        mu_0_pa_s: CARREAU_MU0_PA_S,
        mu_inf_pa_s: CARREAU_MU_INF_PA_S,
        lambda_s: CARREAU_LAMBDA_S,
        n: CARREAU_N,
    };
    case.cement = match model {
        CementModel::Newtonian => return Ok(1.0),
        CementModel::Cannella => Rheology::Carreau {
            law: m_law,
            upscaling: MUp::Cannella,
        },
        CementModel::AverageViscosityA => Rheology::Carreau {
            law: m_law,
            upscaling: MUp::AverageViscosity {
                char_radius_m: R_CHAR_M,
            },
        },
    };
    let mut m = f64::INFINITY;
    for i in 0..=8 {
        for j in 0..=8 {
            for k in 0..=8 {
                let x = [i as f64 / 8.0, j as f64 / 8.0, k as f64 / 8.0];
                let f = case.fluxes(x, t).map_err(exact_err)?;
                m = m.min(f.mu_cement_pa_s / CARREAU_MU0_PA_S);
            }
        }
    }
    Ok(m)
}

fn level(n: usize, dt: f64, e: &MmsErrors, errors: BTreeMap<String, f64>) -> LevelReport {
    LevelReport {
        h: 1.0 / n as f64,
        dt,
        dofs: e.dofs,
        errors,
        wall_seconds: e.wall_seconds,
        extra: BTreeMap::new(),
    }
}

/// Gate check: observed order of `name` ≥ `required`, appended to `failures` otherwise.
pub(crate) fn gate(
    name: &str,
    pts: &[(f64, f64)],
    required: f64,
    observed: &mut BTreeMap<String, f64>,
    req: &mut BTreeMap<String, f64>,
    failures: &mut Vec<String>,
) {
    let o = observed_order(pts);
    observed.insert(name.to_string(), o);
    req.insert(name.to_string(), required);
    if !(o >= required) {
        failures.push(format!(
            "{name}: observed order {o:.3} < required {required}"
        ));
    }
}

fn mesh_levels(quick: bool) -> Vec<usize> {
    if quick {
        vec![4, 6, 8]
    } else {
        // 24³ costs ~80 s per linear solve on the 2-core machine (62 500 unknowns).
        vec![4, 8, 12, 16]
    }
}

/// Fit over the last three levels.
fn last3<T: Copy>(v: &[T]) -> &[T] {
    &v[v.len().saturating_sub(3)..]
}

/// `mms-elasticity`: steady Q1 elasticity; gates u L2 ≥ 1.9, u H1 ≥ 0.95 (Q1 theory: 2 and 1).
pub fn elasticity(quick: bool) -> Result<CaseReport> {
    let setup = elasticity_setup()?;
    let mut levels = Vec::new();
    let mut balances = Vec::new();
    let (mut l2, mut h1) = (Vec::new(), Vec::new());
    for n in mesh_levels(quick) {
        let e = run_mms(&setup, n, Stepping::Steady)?;
        let h = 1.0 / n as f64;
        l2.push((h, e.u_l2));
        h1.push((h, e.u_h1));
        let errors = BTreeMap::from([
            ("u_l2".to_string(), e.u_l2),
            ("u_h1".to_string(), e.u_h1),
            ("p_l2".to_string(), e.p_l2),
            ("step_balance".to_string(), e.balance.max_relative_defect),
        ]);
        balances.push((n, e.balance));
        levels.push(level(n, 0.0, &e, errors));
    }
    let (mut obs, mut req, mut fail) = (BTreeMap::new(), BTreeMap::new(), Vec::new());
    for (n, b) in &balances {
        check_balance(&format!("n = {n}"), b, &mut fail);
    }
    gate("u_l2", last3(&l2), 1.9, &mut obs, &mut req, &mut fail);
    gate("u_h1", last3(&h1), 0.95, &mut obs, &mut req, &mut fail);
    // p ≡ 0 exactly: Dirichlet p = 0 on ∂Ω, no source, dt = ∞ removes div u̇.
    let p_max = levels
        .iter()
        .map(|l| l.errors["p_l2"])
        .fold(0.0f64, f64::max);
    if p_max > 1e-12 {
        fail.push(format!("p must vanish identically, lumped L2 {p_max:.3e}"));
    }
    Ok(CaseReport {
        case: "mms-elasticity".into(),
        pass: fail.is_empty(),
        levels,
        observed_order: obs,
        required_order: req,
        extra: BTreeMap::from([(
            "volume_balance".to_string(),
            json!("steady, p ≡ 0: every phase rate vanishes, the balance is checked (step_balance 0 where all rates are 0)"),
        )]),
        failures: fail,
    })
}

/// How the manufactured cases check the volume balance (JSON field `volume_balance`).
pub const BALANCE_NOTE: &str = "per step and phase: |storage + deformation + outflow - injection - source| / sum of their magnitudes <= 1e-10 (errors.step_balance: the largest over the steps of the level), with the manufactured volume source integrated over the interior boxes";

/// Time stepping of the spatial MMS studies: fields linear in t (`TimeLaw::Linear`), so
/// implicit Euler is exact in time; two steps of 0.5 s to t = 1 s.
pub const MMS_DT_S: f64 = 0.5;
pub const MMS_T_END_S: f64 = 1.0;

/// `mms-biot`: gates u L2 ≥ 1.8 and p L2 ≥ 1.8 (Q1 u, box p: second order, docs/verification.md §3.3).
pub fn biot(quick: bool) -> Result<CaseReport> {
    biot_with(quick, AssemblyOptions::default())
}

/// [`biot`] with assembly `options` (the equal-order study runs it with the pressure
/// stabilisation).
pub fn biot_with(quick: bool, options: AssemblyOptions) -> Result<CaseReport> {
    let setup = biot_setup(TimeLaw::Linear)?;
    let stepping = Stepping::Fixed {
        dt_s: MMS_DT_S,
        t_end_s: MMS_T_END_S,
    };
    let mut levels = Vec::new();
    let mut balances = Vec::new();
    let (mut ul2, mut uh1, mut pl2) = (Vec::new(), Vec::new(), Vec::new());
    for n in mesh_levels(quick) {
        let mesh = structured_box([n, n, n], [1.0, 1.0, 1.0])?;
        let e = run_mms_with(&setup, mesh, stepping, options)?;
        let h = 1.0 / n as f64;
        ul2.push((h, e.u_l2));
        uh1.push((h, e.u_h1));
        pl2.push((h, e.p_l2));
        let errors = BTreeMap::from([
            ("u_l2".to_string(), e.u_l2),
            ("u_h1".to_string(), e.u_h1),
            ("p_l2".to_string(), e.p_l2),
            ("step_balance".to_string(), e.balance.max_relative_defect),
        ]);
        balances.push((n, e.balance));
        levels.push(level(n, MMS_DT_S, &e, errors));
    }
    let (mut obs, mut req, mut fail) = (BTreeMap::new(), BTreeMap::new(), Vec::new());
    for (n, b) in &balances {
        check_balance(&format!("n = {n}"), b, &mut fail);
    }
    gate("u_l2", last3(&ul2), 1.8, &mut obs, &mut req, &mut fail);
    gate("u_h1", last3(&uh1), 0.9, &mut obs, &mut req, &mut fail);
    gate("p_l2", last3(&pl2), 1.8, &mut obs, &mut req, &mut fail);
    Ok(CaseReport {
        case: "mms-biot".into(),
        pass: fail.is_empty(),
        levels,
        observed_order: obs,
        required_order: req,
        extra: BTreeMap::from([("volume_balance".to_string(), json!(BALANCE_NOTE))]),
        failures: fail,
    })
}

/// `mms-two-phase`: Newtonian, Cannella and average-viscosity-A cement; gates p L2 ≥ 0.9 and
/// s L2 ≥ 0.8 for each (full upwinding: s first order, p between 1 and 2, docs/verification.md §3.3); u orders are
/// reported (limited by the first-order coupling through p and s).
///
/// Fields: the plane-strain fields of docs/verification.md §3.2 (`Dimension::PlaneStrain`) on n × n × 1 slabs of
/// [0, 1]² × [0, 1/n] (z faces rollers), so that h = 1/64 is affordable. On the 3D unit cube
/// the pressure error is pre-asymptotic up to h = 1/24: an O(h²) and an opposite O(h) component
/// cancel near h = 1/8, the error peaks near h = 1/14 and decreases beyond (local order 0.5 from
/// 1/20 to 1/24; the truncation errors are first order), see the case README,
/// [`super::mms_anatomy`] and the ignored test `verify_mms::two_phase_cube_pressure_converges`.
pub fn two_phase(quick: bool) -> Result<CaseReport> {
    let stepping = Stepping::Fixed {
        dt_s: MMS_DT_S,
        t_end_s: MMS_T_END_S,
    };
    let models = [
        CementModel::Newtonian,
        CementModel::Cannella,
        CementModel::AverageViscosityA,
    ];
    let setups = models
        .iter()
        .map(|m| two_phase_setup_dim(*m, TimeLaw::Linear, Dimension::PlaneStrain))
        .collect::<Result<Vec<_>>>()?;
    // h = 1/4 is pre-asymptotic for p (order 0.35 from 1/4 to 1/8). Quick: the Newtonian
    // cement on 8, 16, 32; the Carreau cements (≈ 55 s each at n = 32) only on 8, 16, where
    // their p is still pre-asymptotic (Cannella 0.65 from 1/8 to 1/16, 1.19 from 1/16 to
    // 1/32): their p order is gated in the full run only, their s order in both.
    let ns: Vec<usize> = if quick {
        vec![8, 16, 32]
    } else {
        vec![8, 16, 32, 64]
    };
    let carreau_max_n = if quick { 16 } else { usize::MAX };
    let mut levels = Vec::new();
    let mut balance_fail = Vec::new();
    let mut pts: BTreeMap<String, Vec<(f64, f64)>> = BTreeMap::new();
    for n in ns {
        let h = 1.0 / n as f64;
        let mut errors = BTreeMap::new();
        let mut extra = BTreeMap::new();
        let mut wall = 0.0;
        let mut dofs = 0;
        for (m, setup) in models.iter().zip(&setups) {
            if *m != CementModel::Newtonian && n > carreau_max_n {
                continue;
            }
            let e = run_mms_on(setup, structured_box([n, n, 1], [1.0, 1.0, h])?, stepping)?;
            wall += e.wall_seconds;
            dofs = e.dofs;
            errors.insert(
                format!("{}.step_balance", m.key()),
                e.balance.max_relative_defect,
            );
            balance_fail.push((format!("{}, n = {n}", m.key()), e.balance));
            for (k, v) in [
                ("u_l2", e.u_l2),
                ("u_h1", e.u_h1),
                ("p_l2", e.p_l2),
                ("s_l2", e.s_l2),
            ] {
                let name = format!("{}.{k}", m.key());
                errors.insert(name.clone(), v);
                pts.entry(name).or_default().push((h, v));
            }
            extra.insert(format!("{}.wall_seconds", m.key()), json!(e.wall_seconds));
        }
        levels.push(LevelReport {
            h,
            dt: MMS_DT_S,
            dofs,
            errors,
            wall_seconds: wall,
            extra,
        });
    }
    let (mut obs, mut req, mut fail) = (BTreeMap::new(), BTreeMap::new(), Vec::new());
    for (label, b) in &balance_fail {
        check_balance(label, b, &mut fail);
    }
    for m in &models {
        let k = m.key();
        for (e, r) in [("p_l2", 0.9), ("s_l2", 0.8)] {
            let name = format!("{k}.{e}");
            if quick && *m != CementModel::Newtonian && e == "p_l2" {
                // Reported, not gated in the quick variant (see above).
                obs.insert(name.clone(), observed_order(&pts[&name]));
                continue;
            }
            gate(&name, last3(&pts[&name]), r, &mut obs, &mut req, &mut fail);
        }
        for e in ["u_l2", "u_h1"] {
            let name = format!("{k}.{e}");
            obs.insert(name.clone(), observed_order(last3(&pts[&name])));
        }
    }
    let mut extra = BTreeMap::new();
    for m in &models[1..] {
        extra.insert(
            format!("{}.min_mu_ratio_at_t_end", m.key()),
            json!(min_viscosity_ratio(*m, MMS_T_END_S)?),
        );
    }
    extra.insert("volume_balance".to_string(), json!(BALANCE_NOTE));
    extra.insert(
        "fields".to_string(),
        json!("plane strain (docs/verification.md §3.2) on n x n x 1 slabs"),
    );
    Ok(CaseReport {
        case: "mms-two-phase".into(),
        pass: fail.is_empty(),
        levels,
        observed_order: obs,
        required_order: req,
        extra,
        failures: fail,
    })
}
