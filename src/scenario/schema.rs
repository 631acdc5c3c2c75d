//! The scenario file format (TOML). One documented schema; every key has a unit in its name
//! or its doc; unknown keys are errors. See `scenarios/*.toml` for complete examples.

use crate::physics::upscaling::UpscalingModel;
use crate::solver::newton::NewtonParams;
use crate::time::adaptive_euler::TimeStepParams;
use serde::{Deserialize, Serialize};

/// A complete scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Scenario name (used for the default output folder).
    pub name: String,
    /// One-line description.
    #[serde(default)]
    pub description: String,
    /// Unit system of every dimensional value in the file: `si` (m, kg, s; Pa, m², m³/s) or
    /// `mm-g-s` (mm, g, s; lengths in mm, pressures g/(mm s²) = Pa, permeability mm²,
    /// rates mm³/s). Keys keep their SI names; results are always reported in SI.
    #[serde(default)]
    pub units: Units,
    /// Skeleton mechanics: `coupled` (elastic, displacement unknowns) or `rigid`.
    pub mechanics: MechanicsChoice,
    /// Pore fluids: `two-phase` (cement displacing the resident fluid) or `single-phase`.
    pub phases: PhasesChoice,
    /// Mesh.
    pub mesh: MeshSpec,
    /// Skeleton (porous body) parameters.
    pub skeleton: SkeletonSpec,
    /// The injected cement.
    pub cement: FluidSpec,
    /// The resident pore fluid (air in the lab benchmark, marrow in bone).
    pub resident: FluidSpec,
    /// Brooks–Corey relative permeability.
    #[serde(default)]
    pub relative_permeability: RelativePermeabilitySpec,
    /// Injection through the inlet.
    pub injection: InjectionSpec,
    /// Injection device (syringe and cannula) for the injection force.
    #[serde(default)]
    pub device: DeviceSpec,
    /// Boundary tags.
    #[serde(default)]
    pub boundary: BoundarySpec,
    /// Time stepping.
    #[serde(default)]
    pub time: TimeStepParams,
    /// Newton parameters.
    #[serde(default)]
    pub newton: NewtonParams,
    /// The linear-solver backend (`[linear]`: `backend`, `petsc_options`).
    #[serde(default)]
    pub linear: crate::solver::linear::LinearBackendSpec,
    /// Discretization options.
    #[serde(default)]
    pub discretization: DiscretizationSpec,
    /// Output control.
    #[serde(default)]
    pub output: OutputSpec,
}

/// Discretization options (`[discretization]`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DiscretizationSpec {
    /// Pressure stabilisation of the equal-order (Q1/Q1) u–p pair for coupled runs with low
    /// permeability and short steps (docs/numerics.md §5): `{ method = "off" }` (default) or
    /// `{ method = "fluid-pressure-laplacian", factor = 1.0 }` (τ = factor · h²/(4(λ + 2μ)),
    /// dimensionless factor > 0; see `verification/cases/equal-order/README.md`).
    pub pressure_stabilization: crate::assembly::stabilization::PressureStabilization,
}

/// Unit system of a scenario file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Units {
    /// SI: m, kg, s.
    #[default]
    Si,
    /// mm, g, s.
    MmGS,
}

impl Units {
    /// Size of the file's length unit in metres.
    pub fn length_m(self) -> f64 {
        match self {
            Units::Si => 1.0,
            Units::MmGS => 1e-3,
        }
    }
    /// Size of the file's force unit in newtons (g mm/s² = 1e-6 N).
    pub fn force_n(self) -> f64 {
        match self {
            Units::Si => 1.0,
            Units::MmGS => 1e-6,
        }
    }
    /// Size of the file's pressure unit in pascals (g/(mm s²) = 1 Pa).
    pub fn pressure_pa(self) -> f64 {
        self.force_n() / self.length_m().powi(2)
    }
}

/// Skeleton mechanics choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MechanicsChoice {
    /// Elastic skeleton with displacement unknowns.
    Coupled,
    /// Rigid skeleton, no displacement unknowns.
    Rigid,
}

/// Fluid choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PhasesChoice {
    /// Cement and resident fluid.
    TwoPhase,
    /// The cement alone fills the pores (no saturation unknown).
    SinglePhase,
}

/// Mesh specification.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MeshSpec {
    /// The lab-benchmark cylinder with the cannula hole (tags outer_side, top, bottom,
    /// cannula_wall, inlet).
    Cylinder {
        /// Refinement level (each level halves the cells in every direction).
        #[serde(default)]
        level: u32,
        /// Cylinder diameter \[m\].
        #[serde(default = "default_cyl_diameter")]
        diameter_m: f64,
        /// Cylinder height \[m\].
        #[serde(default = "default_cyl_height")]
        height_m: f64,
        /// Cannula outer diameter (the hole) \[m\].
        #[serde(default = "default_cannula_outer")]
        cannula_diameter_m: f64,
        /// Depth of the cannula tip below the top face \[m\] (default: mid-height).
        #[serde(default)]
        tip_depth_m: Option<f64>,
    },
    /// A structured box from the origin (tags x_min … z_max).
    Box {
        /// Cells per direction.
        cells: [usize; 3],
        /// Extents \[m\].
        size_m: [f64; 3],
        /// Distortion: every interior vertex moves by a seeded random vector with components
        /// up to `distortion` × its shortest edge, in [0, 0.25) (default 0: no distortion).
        #[serde(default)]
        distortion: f64,
        /// Seed of the distortion.
        #[serde(default)]
        seed: u64,
    },
    /// A Gmsh MSH 4.1 hexahedral mesh (physical groups become tags).
    Gmsh {
        /// Path, relative to the scenario file's folder.
        file: String,
    },
}

fn default_cyl_diameter() -> f64 {
    0.040
}
fn default_cyl_height() -> f64 {
    0.030
}
fn default_cannula_outer() -> f64 {
    3.0e-3
}

/// Porous skeleton parameters (one material).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkeletonSpec {
    /// Lamé shear modulus μ_L \[Pa\].
    pub lame_mu_pa: f64,
    /// Lamé constant λ_L \[Pa\].
    pub lame_lambda_pa: f64,
    /// Intrinsic permeability K \[m²\].
    pub permeability_m2: f64,
    /// Porosity n^F_0 \[-\].
    pub porosity: f64,
}

/// A pore fluid: Carreau parameters (Newtonian when `mu_inf_pa_s` is absent or equal to
/// `mu0_pa_s`) and, for a non-Newtonian fluid, the upscaling model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    /// Zero-shear viscosity μ_0 \[Pa s\] (the viscosity of a Newtonian fluid).
    pub mu0_pa_s: f64,
    /// Infinite-shear viscosity μ_∞ \[Pa s\] (default: μ_0, Newtonian).
    #[serde(default)]
    pub mu_inf_pa_s: Option<f64>,
    /// Carreau time constant λ_rh \[s\] (default 0).
    #[serde(default)]
    pub lambda_s: f64,
    /// Carreau index n_rh \[-\] (default 1).
    #[serde(default = "one")]
    pub n: f64,
    /// Upscaling model (required for a non-Newtonian fluid).
    #[serde(default)]
    pub upscaling: Option<UpscalingModel>,
}

fn one() -> f64 {
    1.0
}

/// Brooks–Corey parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RelativePermeabilitySpec {
    /// Pore-size distribution index λ_bc > 0.
    pub lambda_bc: f64,
}

impl Default for RelativePermeabilitySpec {
    fn default() -> Self {
        RelativePermeabilitySpec { lambda_bc: 3.0 }
    }
}

/// Injection parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InjectionSpec {
    /// Volumetric flow rate Q \[m³/s\] (0.4 ml/s = 4e-7 m³/s).
    pub rate_m3_per_s: f64,
    /// Injected volume \[m³\]; the run ends at t = volume / rate.
    pub volume_m3: f64,
    /// Tag of the inlet faces.
    #[serde(default = "default_inlet")]
    pub tag: String,
}

fn default_inlet() -> String {
    "inlet".into()
}

/// Injection device: syringe plunger and cannula (docs/model.md §6: not given by the source; the
/// defaults are an 11 G vertebroplasty cannula and a 2 ml syringe, docs/model.md §6.7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeviceSpec {
    /// Syringe plunger diameter \[m\] (default 9.0 mm, a 2 ml syringe).
    pub plunger_diameter_m: f64,
    /// Cannula inner diameter \[m\] (default 2.39 mm, 11 G regular wall).
    pub cannula_inner_diameter_m: f64,
    /// Cannula length \[m\] (default 120 mm).
    pub cannula_length_m: f64,
}

impl Default for DeviceSpec {
    fn default() -> Self {
        DeviceSpec {
            plunger_diameter_m: 9.0e-3,
            cannula_inner_diameter_m: 2.39e-3,
            cannula_length_m: 0.12,
        }
    }
}

/// Which tags are open (p = 0, resident saturation, free outflow) and which are clamped.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoundarySpec {
    /// Open outer walls: p = `outlet_pressure_pa`, s = 1, free outflow of both fluids.
    pub outlet_tags: Vec<String>,
    /// Pressure at the open walls \[Pa\].
    pub outlet_pressure_pa: f64,
    /// Clamped tags (u = 0); the cannula wall by default.
    pub clamped_tags: Vec<String>,
}

impl Default for BoundarySpec {
    fn default() -> Self {
        BoundarySpec {
            outlet_tags: vec!["outer_side".into(), "top".into(), "bottom".into()],
            outlet_pressure_pa: 0.0,
            clamped_tags: vec!["cannula_wall".into()],
        }
    }
}

/// Output control.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSpec {
    /// Write VTU fields (fields.pvd) at these intervals of simulated time \[s\] (0: every step).
    pub field_interval_s: f64,
    /// Write fields at all.
    pub fields: bool,
    /// Save a checkpoint (state, observables, history) at these intervals of simulated time
    /// \[s\], for `vertebrox run --resume DIR` (0: no checkpoints).
    pub checkpoint_interval_s: f64,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            field_interval_s: 0.5,
            fields: true,
            checkpoint_interval_s: 0.5,
        }
    }
}
