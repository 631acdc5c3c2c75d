//! From a [`Scenario`] to what the solver needs: the mesh, the [`Problem`], the injection
//! device and the end time. All values stay in the scenario's unit system (the solver is
//! unit-agnostic); conversion to SI happens only when results are reported.

use super::schema::{FluidSpec, MechanicsChoice, MeshSpec, PhasesChoice, Scenario, Units};
use crate::error::{Error, Result};
use crate::fe::box_geometry::BoxGeometry;
use crate::mesh::HexMesh;
use crate::physics::brooks_corey::BrooksCorey;
use crate::physics::carreau::Carreau;
use crate::physics::flux_closure::FluidLaw;
use crate::physics::hooke::LameParameters;
use crate::physics::tube_flow::Pipe;
use crate::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem,
};
use std::path::Path;

/// The syringe and cannula through which the cement is pushed (docs/model.md §6).
#[derive(Debug, Clone, Copy)]
pub struct InjectionDevice {
    /// Plunger cross-section \[length²\].
    pub plunger_area: f64,
    /// The cannula as a straight pipe.
    pub cannula: Pipe,
}

/// Everything a run needs, in the scenario's units.
pub struct BuiltScenario {
    /// The mesh.
    pub mesh: HexMesh,
    /// Its box-method geometry.
    pub geometry: BoxGeometry,
    /// The discrete problem.
    pub problem: Problem,
    /// The injection device.
    pub device: InjectionDevice,
    /// The cement's Carreau law (for the device pressure loss).
    pub cement: Carreau,
    /// Injection rate \[length³/s\].
    pub rate: f64,
    /// End time \[s\].
    pub t_end_s: f64,
    /// Unit system of all values above.
    pub units: Units,
}

/// Largest mesh a scenario may ask for (cells): beyond this the direct sparse LU of the
/// monolithic system cannot run on one machine, so refuse before allocating.
pub const MAX_CELLS: usize = 2_000_000;

/// Give a parameter error of a lower-level constructor the scenario key it came from.
fn keyed(e: Error, key: &str) -> Error {
    match e {
        Error::InvalidParameter {
            name,
            value,
            expected,
        } => Error::InvalidParameter {
            name: if name.is_empty() || key.ends_with(&name) {
                key.to_string()
            } else {
                format!("{key} ({name})")
            },
            value,
            expected,
        },
        Error::Mesh { message } => Error::Mesh {
            message: format!("{key}: {message}"),
        },
        other => other,
    }
}

/// Like [`keyed`], for a constructor whose parameter names are keys of the table `table`.
fn in_table(e: Error, table: &str) -> Error {
    match e {
        Error::InvalidParameter {
            name,
            value,
            expected,
        } => Error::InvalidParameter {
            name: format!("{table}.{name}"),
            value,
            expected,
        },
        other => keyed(other, table),
    }
}

fn positive(key: &str, v: f64, what: &str) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::invalid(
            key,
            format!("{v:?}"),
            format!("a finite {what} > 0"),
        ))
    }
}

/// Build the fluid law of `spec` (scenario table `key`).
pub fn fluid_law(key: &str, spec: &FluidSpec) -> Result<FluidLaw> {
    positive(
        &format!("{key}.mu0_pa_s"),
        spec.mu0_pa_s,
        "viscosity [Pa s]",
    )?;
    let mu_inf = spec.mu_inf_pa_s.unwrap_or(spec.mu0_pa_s);
    if !(mu_inf.is_finite() && mu_inf >= 0.0 && mu_inf <= spec.mu0_pa_s) {
        return Err(Error::invalid(
            format!("{key}.mu_inf_pa_s"),
            mu_inf,
            format!("a viscosity in [0, mu0_pa_s = {}] Pa s", spec.mu0_pa_s),
        ));
    }
    if !(spec.lambda_s.is_finite() && spec.lambda_s >= 0.0) {
        return Err(Error::invalid(
            format!("{key}.lambda_s"),
            spec.lambda_s,
            "a time constant >= 0 s",
        ));
    }
    if !(spec.n.is_finite() && spec.n > 0.0 && spec.n <= 1.0) {
        return Err(Error::invalid(
            format!("{key}.n"),
            spec.n,
            "a Carreau index in (0, 1]",
        ));
    }
    let carreau =
        Carreau::new(spec.mu0_pa_s, mu_inf, spec.lambda_s, spec.n).map_err(|e| keyed(e, key))?;
    let upscaling = if carreau.is_newtonian() {
        None
    } else {
        let model = spec.upscaling.as_ref().ok_or_else(|| {
            Error::invalid(
                format!("{key}.upscaling"),
                "(missing)",
                "an upscaling model for a non-Newtonian fluid, e.g. { model = \"cannella\" }",
            )
        })?;
        Some(
            model
                .build_for(&carreau)
                .map_err(|e| keyed(e, &format!("{key}.upscaling")))?,
        )
    };
    Ok(FluidLaw { carreau, upscaling })
}

/// Generate or read the mesh of `spec`; `base` is the folder relative file paths refer to.
pub fn mesh(spec: &MeshSpec, base: Option<&Path>) -> Result<HexMesh> {
    match spec {
        MeshSpec::Cylinder {
            level,
            diameter_m,
            height_m,
            cannula_diameter_m,
            tip_depth_m,
        } => {
            // Level 0 has 2560 cells, each level multiplies by 8.
            let estimate = 2560f64 * 8f64.powi((*level).min(30) as i32);
            if estimate > MAX_CELLS as f64 {
                return Err(Error::invalid(
                    "mesh.level",
                    level,
                    format!("a level with at most {MAX_CELLS} cells (level 0: 2560 cells, ×8 per level; at most 3)"),
                ));
            }
            let spec = crate::mesh::CylinderSpec {
                level: *level,
                diameter_m: *diameter_m,
                height_m: *height_m,
                cannula_diameter_m: *cannula_diameter_m,
                tip_depth_m: tip_depth_m.unwrap_or(0.5 * height_m),
            };
            crate::mesh::benchmark_cylinder(&spec).map_err(|e| in_table(e, "mesh"))
        }
        MeshSpec::Box {
            cells,
            size_m,
            distortion,
            seed,
        } => {
            let n = cells
                .iter()
                .try_fold(1usize, |acc, &c| acc.checked_mul(c))
                .unwrap_or(usize::MAX);
            if n > MAX_CELLS {
                return Err(Error::invalid(
                    "mesh.cells",
                    format!("{cells:?} ({n} cells)"),
                    format!("at most {MAX_CELLS} cells in total"),
                ));
            }
            if !(distortion.is_finite() && *distortion >= 0.0 && *distortion < 0.25) {
                return Err(Error::invalid(
                    "mesh.distortion",
                    distortion,
                    "a fraction of the cell size in [0, 0.25)",
                ));
            }
            let mut m =
                crate::mesh::structured_box(*cells, *size_m).map_err(|e| in_table(e, "mesh"))?;
            if *distortion > 0.0 {
                crate::mesh::perturb_interior(&mut m, *distortion, *seed);
                m.validate().map_err(|e| keyed(e, "mesh.distortion"))?;
            }
            Ok(m)
        }
        MeshSpec::Gmsh { file } => {
            let p = match base {
                Some(b) => b.join(file),
                None => Path::new(file).to_path_buf(),
            };
            if file.trim().is_empty() {
                return Err(Error::invalid(
                    "mesh.file",
                    "\"\"",
                    "a path to a Gmsh MSH 4.1 file",
                ));
            }
            if !p.is_file() {
                return Err(Error::invalid(
                    "mesh.file",
                    p.display(),
                    "an existing Gmsh MSH 4.1 file (relative paths refer to the scenario's folder)",
                ));
            }
            let mut m = crate::mesh::read_msh(&p)?;
            // A scenario has one skeleton material: every volume group of the file gets it.
            m.material.iter_mut().for_each(|id| *id = 0);
            if m.cells.len() > MAX_CELLS {
                return Err(Error::invalid(
                    "mesh.file",
                    p.display(),
                    format!("a mesh of at most {MAX_CELLS} cells"),
                ));
            }
            Ok(m)
        }
    }
}

/// Check Newton's parameters (scenario table `newton`).
pub fn validate_newton(p: &crate::solver::newton::NewtonParams) -> Result<()> {
    positive("newton.residual_tol", p.residual_tol, "tolerance")?;
    positive("newton.update_tol", p.update_tol, "tolerance")?;
    if p.max_iterations == 0 {
        return Err(Error::invalid(
            "newton.max_iterations",
            p.max_iterations,
            "at least 1 iteration",
        ));
    }
    if p.line_search_memory == 0 {
        return Err(Error::invalid(
            "newton.line_search_memory",
            p.line_search_memory,
            "at least 1 iterate (1 = monotone line search)",
        ));
    }
    if !(p.krylov_rel_tol > 0.0 && p.krylov_rel_tol < 1.0) {
        return Err(Error::invalid(
            "newton.krylov_rel_tol",
            p.krylov_rel_tol,
            "a relative GMRES tolerance in (0, 1)",
        ));
    }
    if !(p.krylov_forcing_max >= 0.0 && p.krylov_forcing_max < 1.0) {
        return Err(Error::invalid(
            "newton.krylov_forcing_max",
            p.krylov_forcing_max,
            "a largest relative GMRES tolerance in [0, 1) (0: always newton.krylov_rel_tol)",
        ));
    }
    if !(p.flow_krylov_forcing_max >= 0.0 && p.flow_krylov_forcing_max < 1.0) {
        return Err(Error::invalid(
            "newton.flow_krylov_forcing_max",
            p.flow_krylov_forcing_max,
            "a largest relative GMRES tolerance in [0, 1) (0: always newton.krylov_rel_tol)",
        ));
    }
    if p.balance_tol.is_nan() || p.balance_tol <= 0.0 {
        return Err(Error::invalid(
            "newton.balance_tol",
            p.balance_tol,
            "a relative volume-balance tolerance > 0 (inf: no balance test)",
        ));
    }
    Ok(())
}

/// Translate a scenario (`base`: folder of the scenario file, for relative paths).
pub fn build(sc: &Scenario, base: Option<&Path>) -> Result<BuiltScenario> {
    let sk = &sc.skeleton;
    positive("skeleton.lame_mu_pa", sk.lame_mu_pa, "shear modulus")?;
    if !(sk.lame_lambda_pa.is_finite() && sk.lame_lambda_pa > -2.0 / 3.0 * sk.lame_mu_pa) {
        return Err(Error::invalid(
            "skeleton.lame_lambda_pa",
            sk.lame_lambda_pa,
            "a Lamé constant > -2/3 lame_mu_pa",
        ));
    }
    positive(
        "skeleton.permeability_m2",
        sk.permeability_m2,
        "permeability",
    )?;
    if !(sk.porosity > 0.0 && sk.porosity < 1.0) {
        return Err(Error::invalid(
            "skeleton.porosity",
            sk.porosity,
            "a porosity in (0, 1)",
        ));
    }
    sc.time.validate()?;
    validate_newton(&sc.newton)?;
    let out = &sc.output;
    if !(out.field_interval_s.is_finite() && out.field_interval_s >= 0.0) {
        return Err(Error::invalid(
            "output.field_interval_s",
            out.field_interval_s,
            "a finite interval >= 0 s (0: every step)",
        ));
    }
    if !(out.checkpoint_interval_s.is_finite() && out.checkpoint_interval_s >= 0.0) {
        return Err(Error::invalid(
            "output.checkpoint_interval_s",
            out.checkpoint_interval_s,
            "a finite interval >= 0 s (0: no checkpoints)",
        ));
    }
    if !sc.boundary.outlet_pressure_pa.is_finite() {
        return Err(Error::invalid(
            "boundary.outlet_pressure_pa",
            sc.boundary.outlet_pressure_pa,
            "a finite pressure [Pa]",
        ));
    }
    let cement_law = fluid_law("cement", &sc.cement)?;
    if sc.phases == PhasesChoice::TwoPhase {
        fluid_law("resident", &sc.resident)?;
    }
    let mesh = mesh(&sc.mesh, base)?;
    let mechanics = match sc.mechanics {
        MechanicsChoice::Coupled => Mechanics::Coupled,
        MechanicsChoice::Rigid => Mechanics::Rigid,
    };
    let phases = match sc.phases {
        PhasesChoice::SinglePhase => Phases::Single {
            fluid: cement_law.clone(),
        },
        PhasesChoice::TwoPhase => Phases::Two {
            cement: cement_law.clone(),
            marrow: fluid_law("resident", &sc.resident)?,
            relative_permeability: BrooksCorey::new(sc.relative_permeability.lambda_bc)
                .map_err(|e| keyed(e, "relative_permeability.lambda_bc"))?,
        },
    };
    let material = Material {
        permeability_m2: sk.permeability_m2,
        porosity: sk.porosity,
        lame: LameParameters {
            mu_pa: sk.lame_mu_pa,
            lambda_pa: sk.lame_lambda_pa,
        },
    };
    let inj = &sc.injection;
    let rate = positive("injection.rate_m3_per_s", inj.rate_m3_per_s, "flow rate")?;
    let volume = positive("injection.volume_m3", inj.volume_m3, "volume")?;
    let mut boundary = vec![BoundaryCondition::Injection {
        tag: inj.tag.clone(),
        rate_m3_per_s: rate,
    }];
    for tag in &sc.boundary.outlet_tags {
        boundary.push(BoundaryCondition::Dirichlet {
            tag: tag.clone(),
            field: Field::Pressure,
            value: FieldValue::Constant(sc.boundary.outlet_pressure_pa),
        });
        boundary.push(BoundaryCondition::Dirichlet {
            tag: tag.clone(),
            field: Field::Saturation,
            value: FieldValue::Constant(1.0),
        });
    }
    if mechanics == Mechanics::Coupled {
        for tag in &sc.boundary.clamped_tags {
            for k in 0..3 {
                boundary.push(BoundaryCondition::Dirichlet {
                    tag: tag.clone(),
                    field: Field::Displacement(k),
                    value: FieldValue::Constant(0.0),
                });
            }
        }
    }
    mesh.tag_id(&inj.tag)
        .map_err(|e| keyed(e, "injection.tag"))?;
    for tag in &sc.boundary.outlet_tags {
        mesh.tag_id(tag)
            .map_err(|e| keyed(e, "boundary.outlet_tags"))?;
    }
    if mechanics == Mechanics::Coupled {
        for tag in &sc.boundary.clamped_tags {
            mesh.tag_id(tag)
                .map_err(|e| keyed(e, "boundary.clamped_tags"))?;
        }
    }
    for bc in &boundary {
        mesh.tag_id(bc.tag())?;
    }
    let dev = &sc.device;
    positive(
        "device.plunger_diameter_m",
        dev.plunger_diameter_m,
        "diameter",
    )?;
    positive(
        "device.cannula_inner_diameter_m",
        dev.cannula_inner_diameter_m,
        "diameter",
    )?;
    positive("device.cannula_length_m", dev.cannula_length_m, "length")?;
    let cannula = Pipe::new(0.5 * dev.cannula_inner_diameter_m, dev.cannula_length_m)
        .map_err(|e| keyed(e, "device"))?;
    let device = InjectionDevice {
        plunger_area: std::f64::consts::PI * 0.25 * dev.plunger_diameter_m.powi(2),
        cannula,
    };
    // Pressure scale for the unknowns: radial Darcy flow from the inlet, p ~ μ v L / K with
    // v = Q/A_inlet, L = √A_inlet and μ the cement viscosity at the Darcy shear rate v/√K.
    // Dimensionally consistent, so the scaled system is the same in every unit system.
    let geometry = BoxGeometry::new(&mesh)?;
    let inlet_area = geometry.tag_area(mesh.tag_id(&inj.tag)?);
    if !(volume / rate).is_finite() {
        return Err(Error::invalid(
            "injection.volume_m3",
            volume,
            format!("a volume whose injection time volume / rate_m3_per_s is finite (rate {rate})"),
        ));
    }
    if inlet_area <= 0.0 {
        return Err(Error::invalid(
            "injection.tag",
            &inj.tag,
            "a tag with boundary faces of positive area",
        ));
    }
    let v_in = rate / inlet_area;
    let mu_ref = cement_law
        .carreau
        .viscosity(v_in / sk.permeability_m2.sqrt());
    let pressure_scale =
        (mu_ref * v_in * inlet_area.sqrt() / sk.permeability_m2).max(f64::MIN_POSITIVE);
    let problem = Problem {
        physics: Physics { mechanics, phases },
        materials: vec![material],
        boundary,
        sources: None,
        initial: InitialState::default(),
        pressure_scale_pa: pressure_scale,
    };
    Ok(BuiltScenario {
        mesh,
        geometry,
        problem,
        device,
        cement: cement_law.carreau,
        rate,
        t_end_s: volume / rate,
        units: sc.units,
    })
}
