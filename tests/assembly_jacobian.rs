//! The analytic Jacobian of the monolithic system against central finite differences of the
//! residual, at random admissible states, for every physics option (style rule 4: the element
//! Jacobian is tested against a numerical one). Compared in the scaled form Newton uses
//! (rows normalised by their ℓ1 norm times the variable scales), so 1e-6 is a relative error.

#![allow(clippy::needless_range_loop)] // index loops mirror the formulas

use std::sync::Arc;
use vertebrox::assembly::stabilization::PressureStabilization;
use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::fe::BoxGeometry;
use vertebrox::mesh::{perturb_interior, structured_box, SplitMix64};
use vertebrox::physics::average_viscosity::{AverageViscosity, Variant};
use vertebrox::physics::brooks_corey::BrooksCorey;
use vertebrox::physics::capillary_bundle::CapillaryBundle;
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::flux_closure::FluidLaw;
use vertebrox::physics::hooke::LameParameters;
use vertebrox::physics::upscaling::Upscaling;
use vertebrox::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem,
};
use vertebrox::solver::csc_matrix::CscMatrix;
use vertebrox::solver::newton::{LinearSolverChoice, Newton, NewtonParams, NonlinearSystem};

fn cement(upscaling: Option<Arc<dyn Upscaling>>) -> FluidLaw {
    match upscaling {
        None => FluidLaw::newtonian(50.0).unwrap(),
        Some(u) => FluidLaw::new(Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap(), Some(u)).unwrap(),
    }
}

fn problem(
    mechanics: Mechanics,
    two_phase: bool,
    upscaling: Option<Arc<dyn Upscaling>>,
) -> Problem {
    let c = cement(upscaling.clone());
    let phases = if two_phase {
        let marrow = match upscaling {
            None => FluidLaw::newtonian(2.0).unwrap(),
            Some(u) => FluidLaw::new(Carreau::new(10.0, 1.0, 10.0, 0.5).unwrap(), Some(u)).unwrap(),
        };
        Phases::Two {
            cement: c,
            marrow,
            relative_permeability: BrooksCorey::new(2.0).unwrap(),
        }
    } else {
        Phases::Single { fluid: c }
    };
    let mut boundary = vec![
        BoundaryCondition::Dirichlet {
            tag: "x_min".into(),
            field: Field::Pressure,
            value: FieldValue::Constant(0.0),
        },
        BoundaryCondition::Dirichlet {
            tag: "x_min".into(),
            field: Field::Saturation,
            value: FieldValue::Constant(1.0),
        },
        BoundaryCondition::Injection {
            tag: "x_max".into(),
            rate_m3_per_s: 1e-7,
        },
        BoundaryCondition::Traction {
            tag: "z_max".into(),
            traction_pa: [10.0, -20.0, 30.0],
        },
    ];
    for k in 0..3 {
        boundary.push(BoundaryCondition::Dirichlet {
            tag: "z_min".into(),
            field: Field::Displacement(k),
            value: FieldValue::Constant(0.0),
        });
    }
    Problem {
        physics: Physics { mechanics, phases },
        materials: vec![Material {
            permeability_m2: 2.1e-9,
            porosity: 0.8,
            lame: LameParameters::new(3.85e6, 5.77e6).unwrap(),
        }],
        boundary,
        sources: None,
        initial: InitialState::default(),
        pressure_scale_pa: 5e6,
    }
}

fn check(mechanics: Mechanics, two_phase: bool, upscaling: Option<Arc<dyn Upscaling>>, seed: u64) {
    check_with(
        mechanics,
        two_phase,
        upscaling,
        seed,
        PressureStabilization::Off,
    );
}

/// A random admissible state `x` (returned) and old state (set in `sys`, with dt = 0.1 s,
/// t = 1 s): pressures of a few MPa over millimetres, as near the benchmark's inlet (Darcy
/// shear rates ~10–100 1/s, deep in the cement's shear-thinning range, λ_rh = 1.38 s, so the
/// closure's derivatives matter); saturations inside (0.05, 0.95); micrometre displacements.
/// The old pressure is random only with `old_pressure` (zero otherwise).
fn random_state(sys: &mut TpmSystem<'_>, seed: u64, old_pressure: bool) -> Vec<f64> {
    let n = sys.len();
    let bs = sys.dofs.block;
    let mut rng = SplitMix64::new(seed);
    let mut x = vec![0.0; n];
    let mut x_old = vec![0.0; n];
    for v in 0..sys.dofs.n_vertices {
        x[v * bs + sys.dofs.p] = 5e6 * (1.0 + rng.next_symmetric());
        if old_pressure {
            x_old[v * bs + sys.dofs.p] = 5e6 * (1.0 + rng.next_symmetric());
        }
        if let Some(s) = sys.dofs.s {
            x[v * bs + s] = 0.5 + 0.45 * rng.next_symmetric();
            x_old[v * bs + s] = 0.5 + 0.45 * rng.next_symmetric();
        }
        if let Some(u) = sys.dofs.u {
            for k in 0..3 {
                x[v * bs + u + k] = 1e-6 * rng.next_symmetric();
                x_old[v * bs + u + k] = 1e-6 * rng.next_symmetric();
            }
        }
    }
    sys.x_old = x_old;
    sys.dt_s = 0.1;
    sys.time_s = 1.0;
    x
}

fn check_with(
    mechanics: Mechanics,
    two_phase: bool,
    upscaling: Option<Arc<dyn Upscaling>>,
    seed: u64,
    stabilization: PressureStabilization,
) {
    let label = format!(
        "{mechanics:?} two_phase={two_phase} {:?} {stabilization:?}",
        upscaling.as_ref().map(|u| u.name())
    );
    let mut mesh = structured_box([3, 2, 2], [0.01, 0.008, 0.006]).unwrap();
    perturb_interior(&mut mesh, 0.2, seed);
    let geom = BoxGeometry::new(&mesh).unwrap();
    let prob = problem(mechanics, two_phase, upscaling);
    let options = AssemblyOptions {
        pressure_stabilization: stabilization,
        ..AssemblyOptions::default()
    };
    let mut sys = TpmSystem::new(&mesh, &geom, &prob, options).unwrap();
    let n = sys.len();
    // The stabilisation acts on p − p_old: a random old pressure as well (drawn only then,
    // so that the other cases keep their random states).
    let x = random_state(&mut sys, seed, stabilization.is_active());
    let mut jac = sys.jacobian_pattern();
    let mut r0 = vec![0.0; n];
    sys.evaluate(&x, &mut r0, Some(&mut jac)).unwrap();
    let scale = sys.variable_scale();
    // Row scale as Newton computes it.
    let mut row_sum = vec![0.0; n];
    for j in 0..n {
        for k in jac.col_ptr[j]..jac.col_ptr[j + 1] {
            row_sum[jac.row_idx[k]] += jac.values[k].abs() * scale[j];
        }
    }
    let mut rp = vec![0.0; n];
    let mut rm = vec![0.0; n];
    let mut worst = 0.0f64;
    for j in 0..n {
        let h = 1e-6 * scale[j];
        let mut xp = x.clone();
        xp[j] += h;
        let mut xm = x.clone();
        xm[j] -= h;
        sys.evaluate(&xp, &mut rp, None).unwrap();
        sys.evaluate(&xm, &mut rm, None).unwrap();
        for i in 0..n {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            let an = jac.position(i, j).map(|k| jac.values[k]).unwrap_or(0.0);
            let err = (fd - an).abs() * scale[j] / row_sum[i].max(f64::MIN_POSITIVE);
            if err > worst {
                worst = err;
            }
            assert!(
                err <= 1e-6,
                "{label}: J[{i}][{j}] analytic {an:.6e} vs FD {fd:.6e} (scaled error {err:.2e})"
            );
        }
    }
    eprintln!("{label}: worst scaled error {worst:.2e}");
}

/// The cached constant parts (element operators, the momentum rows' Jacobian, the deformation
/// term's displacement columns set from s^β/Δt times their summed operator) against the
/// path of meshes beyond the cache budget, which computes and scatters everything per cell:
/// the same residual and Jacobian at a random state, up to round-off (the deformation
/// entries sum s^β·G/Δt per cell on one path and multiply the summed G on the other: a few
/// ulps of the row's largest entry, so 1e-12 of it). On perturbed meshes every cell keeps its
/// own operator; on the plain box translated cells share operators where theirs come out
/// bitwise equal (fewer operators than cells), the same numbers either way.
#[test]
fn cached_and_recomputed_mechanics_assemble_the_same_system() {
    // The unperturbed box: its cells are translated copies, whose operators the cache shares.
    for (two_phase, stabilization, perturbed) in [
        (true, PressureStabilization::Off, true),
        (false, PressureStabilization::Off, true),
        (true, PressureStabilization::STANDARD, true),
        (true, PressureStabilization::Off, false),
    ] {
        let mut mesh = structured_box([3, 2, 2], [0.01, 0.008, 0.006]).unwrap();
        if perturbed {
            perturb_interior(&mut mesh, 0.2, 11);
        }
        let geom = BoxGeometry::new(&mesh).unwrap();
        let prob = problem(Mechanics::Coupled, two_phase, None);
        let assemble = |cache_mechanics: bool| {
            let options = AssemblyOptions {
                pressure_stabilization: stabilization,
                cache_mechanics,
                ..AssemblyOptions::default()
            };
            let mut sys = TpmSystem::new(&mesh, &geom, &prob, options).unwrap();
            let kept = sys.distinct_mechanics_operators();
            // The cached path's cells keep their flow rows and columns alone (compact local
            // Jacobians: 8 vertices × 2 or 1 flow unknowns), the other path all 8 × block.
            let flow = if two_phase { 2 } else { 1 };
            let local = if cache_mechanics {
                8 * flow
            } else {
                8 * (3 + flow)
            };
            assert_eq!(sys.local_jacobian_len(), local * local);
            if !cache_mechanics {
                assert_eq!(kept, 0);
            } else if perturbed {
                assert_eq!(kept, mesh.cells.len(), "perturbed cells share no operator");
            } else {
                assert!(
                    kept < mesh.cells.len(),
                    "{kept} operators for translated cells"
                );
            }
            let x = random_state(&mut sys, 5, true);
            let mut jac = sys.jacobian_pattern();
            let mut r = vec![0.0; sys.len()];
            sys.evaluate(&x, &mut r, Some(&mut jac)).unwrap();
            (r, jac)
        };
        let (r1, j1) = assemble(true);
        let (r2, j2) = assemble(false);
        let label = format!("two_phase={two_phase} {stabilization:?} perturbed={perturbed}");
        // The residuals are computed the same way on both paths: bitwise equal.
        assert_eq!(r1, r2, "{label}: residuals differ");
        let mut row_max = vec![0.0f64; j1.n];
        for j in 0..j1.n {
            for k in j1.col_ptr[j]..j1.col_ptr[j + 1] {
                row_max[j1.row_idx[k]] = row_max[j1.row_idx[k]].max(j1.values[k].abs());
            }
        }
        let mut differing = 0;
        for j in 0..j1.n {
            for k in j1.col_ptr[j]..j1.col_ptr[j + 1] {
                let i = j1.row_idx[k];
                let d = (j1.values[k] - j2.values[k]).abs();
                assert!(
                    d <= 1e-12 * row_max[i],
                    "{label}: J[{i}][{j}] cached {:e} vs recomputed {:e}",
                    j1.values[k],
                    j2.values[k]
                );
                differing += usize::from(d > 0.0);
            }
        }
        eprintln!("{label}: {differing} entries differ by round-off");
    }
}

/// `evaluate_refresh` into a Jacobian that holds an earlier evaluation (another state, old
/// state and step) leaves the constant momentum rows as they are and sets everything else:
/// the residual and every Jacobian value are bitwise those of a full evaluation (the same
/// operations on the entries it sets), Dirichlet rows of both kinds (displacement on
/// `z_min`, pressure and saturation on `x_min`) included. The earlier Jacobian differs from
/// the new one in the balance rows, so stale entries there would show.
#[test]
fn refreshed_jacobian_is_the_full_evaluation() {
    for (two_phase, stabilization) in [
        (true, PressureStabilization::Off),
        (false, PressureStabilization::Off),
        (true, PressureStabilization::STANDARD),
    ] {
        let mut mesh = structured_box([3, 2, 2], [0.01, 0.008, 0.006]).unwrap();
        perturb_interior(&mut mesh, 0.2, 11);
        let geom = BoxGeometry::new(&mesh).unwrap();
        let prob = problem(Mechanics::Coupled, two_phase, None);
        let options = AssemblyOptions {
            pressure_stabilization: stabilization,
            ..AssemblyOptions::default()
        };
        let mut sys = TpmSystem::new(&mesh, &geom, &prob, options).unwrap();
        let label = format!("two_phase={two_phase} {stabilization:?}");
        let x1 = random_state(&mut sys, 5, true);
        let mut held = sys.jacobian_pattern();
        let mut r = vec![0.0; sys.len()];
        sys.evaluate(&x1, &mut r, Some(&mut held)).unwrap();
        let earlier = held.values.clone();
        // Another state, old state and step.
        let x2 = random_state(&mut sys, 6, true);
        sys.dt_s = 0.05;
        let mut r_refreshed = vec![0.0; sys.len()];
        sys.evaluate_refresh(&x2, &mut r_refreshed, &mut held)
            .unwrap();
        let mut full = sys.jacobian_pattern();
        let mut r_full = vec![0.0; sys.len()];
        sys.evaluate(&x2, &mut r_full, Some(&mut full)).unwrap();
        assert_eq!(r_refreshed, r_full, "{label}: residuals differ");
        let changed = earlier
            .iter()
            .zip(&full.values)
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            changed > 0,
            "{label}: the two states give the same Jacobian"
        );
        for (k, (a, b)) in held.values.iter().zip(&full.values).enumerate() {
            assert!(
                a.to_bits() == b.to_bits(),
                "{label}: entry {k}: refreshed {a:e}, full {b:e}"
            );
        }
    }
}

/// The compact flow block a coupled system offers (`flow_block_values`) is bitwise the flow
/// rows × flow columns of its Jacobian in that sub-matrix's CSC order, the Dirichlet rows of
/// pressure and saturation (`x_min`) included, with one and two fluids; a rigid system offers
/// none (its Jacobian is the flow block).
#[test]
fn flow_block_values_are_the_jacobians_flow_block() {
    for (mechanics, two_phase) in [
        (Mechanics::Coupled, true),
        (Mechanics::Coupled, false),
        (Mechanics::Rigid, true),
    ] {
        let mut mesh = structured_box([3, 2, 2], [0.01, 0.008, 0.006]).unwrap();
        perturb_interior(&mut mesh, 0.2, 11);
        let geom = BoxGeometry::new(&mesh).unwrap();
        let prob = problem(mechanics, two_phase, None);
        let mut sys = TpmSystem::new(&mesh, &geom, &prob, AssemblyOptions::default()).unwrap();
        let label = format!("{mechanics:?} two_phase={two_phase}");
        assert!(
            sys.flow_block_values().is_none(),
            "{label}: before any evaluation"
        );
        let x = random_state(&mut sys, 7, true);
        let mut jac = sys.jacobian_pattern();
        let mut r = vec![0.0; sys.len()];
        sys.evaluate(&x, &mut r, Some(&mut jac)).unwrap();
        let Some(u) = sys.dofs.u else {
            assert!(sys.flow_block_values().is_none(), "{label}");
            continue;
        };
        let bs = sys.dofs.block;
        let is_flow = |i: usize| !(u..u + 3).contains(&(i % bs));
        let mut expected = Vec::new();
        let mut dirichlet_diagonals = 0;
        for j in (0..jac.n).filter(|&j| is_flow(j)) {
            for k in jac.col_ptr[j]..jac.col_ptr[j + 1] {
                let i = jac.row_idx[k];
                if is_flow(i) {
                    expected.push(jac.values[k]);
                    // A Dirichlet row's diagonal is 1 with every other entry of its row 0.
                    dirichlet_diagonals += usize::from(i == j && jac.values[k] == 1.0);
                }
            }
        }
        assert!(
            dirichlet_diagonals > 0,
            "{label}: no Dirichlet flow rows seen"
        );
        let got = sys
            .flow_block_values()
            .expect("coupled systems offer the flow block");
        assert_eq!(got.len(), expected.len(), "{label}: length");
        for (k, (a, b)) in got.iter().zip(&expected).enumerate() {
            assert!(
                a.to_bits() == b.to_bits(),
                "{label}: entry {k}: flow block {a:e}, Jacobian {b:e}"
            );
        }
        // A residual-only evaluation leaves the values of the last Jacobian.
        let y = random_state(&mut sys, 8, true);
        sys.evaluate(&y, &mut r, None).unwrap();
        assert_eq!(sys.flow_block_values(), Some(&expected[..]), "{label}");
    }
}

/// A system that checks Newton's side of the refresh contract: every `evaluate_refresh`
/// receives the Jacobian of the system's last evaluation with a Jacobian, bitwise unmodified.
struct RefreshChecked<'s, 'm> {
    inner: &'s mut TpmSystem<'m>,
    last: Option<Vec<f64>>,
    full: usize,
    refreshed: usize,
}

impl NonlinearSystem for RefreshChecked<'_, '_> {
    fn len(&self) -> usize {
        self.inner.len()
    }
    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jacobian: Option<&mut CscMatrix>,
    ) -> vertebrox::error::Result<()> {
        match jacobian {
            Some(j) => {
                self.inner.evaluate(x, r, Some(&mut *j))?;
                self.full += 1;
                self.last = Some(j.values.clone());
                Ok(())
            }
            None => self.inner.evaluate(x, r, None),
        }
    }
    fn evaluate_refresh(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jacobian: &mut CscMatrix,
    ) -> vertebrox::error::Result<()> {
        let last = self
            .last
            .as_ref()
            .expect("a refresh after a full evaluation");
        assert!(
            last.iter()
                .zip(&jacobian.values)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "refresh of a Jacobian changed since the last evaluation"
        );
        self.inner.evaluate_refresh(x, r, jacobian)?;
        self.refreshed += 1;
        self.last = Some(jacobian.values.clone());
        Ok(())
    }
    fn jacobian_pattern(&self) -> CscMatrix {
        self.inner.jacobian_pattern()
    }
    fn variable_scale(&self) -> Vec<f64> {
        self.inner.variable_scale()
    }
    fn max_step(&self, x: &[f64], dx: &[f64]) -> f64 {
        self.inner.max_step(x, dx)
    }
    fn trial_point(&self, x: &[f64], dx: &[f64], alpha: f64, out: &mut [f64]) {
        self.inner.trial_point(x, dx, alpha, out)
    }
    fn flow_blocks(&self) -> Option<(usize, usize)> {
        self.inner.flow_blocks()
    }
    fn balance_defect(&self) -> f64 {
        self.inner.balance_defect()
    }
    fn flow_block_values(&self) -> Option<&[f64]> {
        self.inner.flow_block_values()
    }
    fn block_split(&self) -> Option<Vec<bool>> {
        self.inner.block_split()
    }
}

/// Newton on a coupled two-phase step refreshes the Jacobian only when it holds the last
/// evaluation unmodified (checked entry by entry at every refresh), refreshes at all on the
/// block preconditioner's path (which scales on the fly), and starts every solve with a full
/// evaluation; with `linear_solver = direct`, which scales the Jacobian in place for its LU,
/// it never refreshes. Both converge to the same state up to the Newton tolerances.
#[test]
fn newton_refreshes_only_an_unmodified_jacobian() {
    let mut mesh = structured_box([3, 2, 2], [0.01, 0.008, 0.006]).unwrap();
    perturb_interior(&mut mesh, 0.2, 11);
    let geom = BoxGeometry::new(&mesh).unwrap();
    let prob = problem(Mechanics::Coupled, true, None);
    let mut solutions = Vec::new();
    let mut pressure_layout = (0, 0);
    for linear_solver in [LinearSolverChoice::Cpr, LinearSolverChoice::Direct] {
        let mut sys = TpmSystem::new(&mesh, &geom, &prob, AssemblyOptions::default()).unwrap();
        pressure_layout = (sys.dofs.block, sys.dofs.p);
        let x0 = sys.initial_state();
        sys.x_old = x0.clone();
        sys.dt_s = 0.1;
        sys.time_s = 0.1;
        let mut checked = RefreshChecked {
            inner: &mut sys,
            last: None,
            full: 0,
            refreshed: 0,
        };
        let mut newton = Newton::new(
            &checked,
            NewtonParams {
                linear_solver,
                ..NewtonParams::default()
            },
        );
        let mut x = x0.clone();
        let info = newton.solve(&mut checked, &mut x).unwrap();
        // A second solve from the converged state: again a full first evaluation.
        let full_before = checked.full;
        let mut y = x.clone();
        newton.solve(&mut checked, &mut y).unwrap();
        assert_eq!(
            checked.full,
            full_before + 1,
            "{linear_solver:?}: second solve"
        );
        eprintln!(
            "{linear_solver:?}: {} Newton iterations, {} full evaluations, {} refreshes",
            info.iterations, checked.full, checked.refreshed
        );
        assert!(info.iterations >= 2, "{linear_solver:?}: a nonlinear step");
        match linear_solver {
            LinearSolverChoice::Direct => assert_eq!(checked.refreshed, 0),
            _ => assert!(checked.refreshed > 0, "{linear_solver:?}: no refresh"),
        }
        solutions.push(x);
    }
    // After quadratic convergence each solution lies within about the square of its last
    // scaled update of the root, far below the update tolerance 1e-8 of the pressure scale
    // (5e6 Pa): their difference is bounded by that tolerance with room.
    let (bs, po) = (pressure_layout.0, pressure_layout.1);
    for (i, (a, b)) in solutions[0].iter().zip(&solutions[1]).enumerate() {
        if i % bs == po {
            assert!((a - b).abs() <= 1e-8 * 5e6, "pressure dof {i}: {a} vs {b}");
        }
    }
}

fn models() -> Vec<Option<Arc<dyn Upscaling>>> {
    vec![
        None,
        Some(Arc::new(CapillaryBundle::cannella())),
        Some(Arc::new(CapillaryBundle::hirasaki_pope())),
        Some(Arc::new(
            AverageViscosity::new(0.32e-3, Variant::A).unwrap(),
        )),
        Some(Arc::new(
            AverageViscosity::new(0.32e-3, Variant::B).unwrap(),
        )),
        Some(Arc::new(
            AverageViscosity::new(0.32e-3, Variant::C).unwrap(),
        )),
    ]
}

#[test]
fn jacobian_rigid_single_phase() {
    for (k, m) in models().into_iter().enumerate() {
        check(Mechanics::Rigid, false, m, 11 + k as u64);
    }
}

#[test]
fn jacobian_rigid_two_phase() {
    for (k, m) in models().into_iter().enumerate() {
        check(Mechanics::Rigid, true, m, 21 + k as u64);
    }
}

#[test]
fn jacobian_coupled_single_phase() {
    for (k, m) in models().into_iter().enumerate() {
        check(Mechanics::Coupled, false, m, 31 + k as u64);
    }
}

#[test]
fn jacobian_coupled_two_phase() {
    for (k, m) in models().into_iter().enumerate() {
        check(Mechanics::Coupled, true, m, 41 + k as u64);
    }
}

/// The pressure stabilisation (Aguilar et al. 2008) with c_τ = 20: τ/Δt = 20 h²/(4(λ+2μ)Δt)
/// ≈ 4e-11 m²/(Pa s) on this mesh (h ≈ 3 mm, λ+2μ = 13.5 MPa, Δt = 0.1 s), as large as the
/// Darcy coefficient K/μ_C = 4.2e-11, so an error in its derivatives shows in the scaled rows.
#[test]
fn jacobian_coupled_stabilised() {
    let stab = PressureStabilization::FluidPressureLaplacian { factor: 20.0 };
    let few: Vec<Option<Arc<dyn Upscaling>>> =
        vec![None, Some(Arc::new(CapillaryBundle::cannella()))];
    for (k, m) in few.into_iter().enumerate() {
        check_with(Mechanics::Coupled, false, m.clone(), 51 + k as u64, stab);
        check_with(Mechanics::Coupled, true, m, 61 + k as u64, stab);
    }
}

/// Faces upwinded on a vertex that holds none of a phase (s = 1: no cement, where the
/// Brooks–Corey k_r and k_r' of the cement both vanish) add nothing for that phase, and the
/// assembly skips their rheology closure. Against the same state with δ = 1e-9 of cement at
/// those vertices: the Jacobian agrees to 1e-7 of each row's ℓ1 norm (its entries move by
/// O(δ) relative through the mobile phase's k_r), and the residual is the trace state's
/// linearised, r(x_trace) + J(x_trace)(x − x_trace), to 1e-10 of the row's magnitude
/// Σ_j |J_ij x_j| + |r_i|. The remainder is O(δ²), and the cement's own terms at the trace
/// state (λ_BC = 2: k_r = δ²(1 − (1 − δ)²) ≈ 2δ³ = 2e-27, |k_r'| ≈ 6δ² = 6e-18) lie far below
/// both tolerances, while the marrow's k_r = s⁴ moves the Jacobian by 4δ = 4e-9 relative, 25×
/// under its tolerance. The cement-free state evaluates fewer closures (Carreau cement and
/// marrow: every face with a mobile upwind phase calls one).
#[test]
fn faces_without_the_phase_upwind_add_nothing_and_skip_the_closure() {
    let mut mesh = structured_box([3, 2, 2], [0.01, 0.008, 0.006]).unwrap();
    perturb_interior(&mut mesh, 0.2, 5);
    let geom = BoxGeometry::new(&mesh).unwrap();
    let prob = problem(Mechanics::Rigid, true, models()[1].clone());
    let mut sys = TpmSystem::new(&mesh, &geom, &prob, AssemblyOptions::default()).unwrap();
    let x = random_state(&mut sys, 5, false);
    let (bs, so, nv) = (sys.dofs.block, sys.dofs.s.unwrap(), sys.dofs.n_vertices);
    let with_saturation = |value: f64| {
        let mut y = x.clone();
        for v in (0..nv).step_by(2) {
            y[v * bs + so] = value;
        }
        y
    };
    let n = sys.len();
    let mut run = |y: &[f64]| {
        let mut r = vec![0.0; n];
        let mut j = sys.jacobian_pattern();
        let before = sys.closure_calls;
        sys.evaluate(y, &mut r, Some(&mut j)).unwrap();
        (r, j, sys.closure_calls - before)
    };
    let (x_free, x_trace) = (with_saturation(1.0), with_saturation(1.0 - 1e-9));
    let (r_free, j_free, calls_free) = run(&x_free);
    let (r_trace, j_trace, calls_trace) = run(&x_trace);
    assert!(
        calls_free < calls_trace,
        "{calls_free} vs {calls_trace} closures"
    );
    let mut row_norm = vec![0.0f64; n];
    let mut magnitude: Vec<f64> = r_trace.iter().map(|r| r.abs()).collect();
    let mut linearised = r_trace.clone();
    for c in 0..n {
        for k in j_trace.col_ptr[c]..j_trace.col_ptr[c + 1] {
            let (i, v) = (j_trace.row_idx[k], j_trace.values[k]);
            row_norm[i] += v.abs();
            magnitude[i] += (v * x_trace[c]).abs();
            linearised[i] += v * (x_free[c] - x_trace[c]);
        }
    }
    for i in 0..n {
        let d = (r_free[i] - linearised[i]).abs();
        assert!(
            d <= 1e-10 * magnitude[i],
            "residual {i}: {d:e} of {:e}",
            magnitude[i]
        );
    }
    for c in 0..n {
        for k in j_trace.col_ptr[c]..j_trace.col_ptr[c + 1] {
            let i = j_trace.row_idx[k];
            let d = (j_free.values[k] - j_trace.values[k]).abs();
            assert!(
                d <= 1e-7 * row_norm[i],
                "J[{i}][{c}]: {d:e} of {:e}",
                row_norm[i]
            );
        }
    }
}
