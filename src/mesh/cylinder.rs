//! (in progress)
use super::hex_mesh::HexMesh;
/// Spec.
#[derive(Debug, Clone)]
pub struct CylinderSpec {
    pub level: u32,
    pub diameter_m: f64,
    pub height_m: f64,
    pub cannula_diameter_m: f64,
    pub tip_depth_m: f64,
}
/// (in progress)
pub fn benchmark_cylinder(_spec: &CylinderSpec) -> crate::Result<HexMesh> {
    Err(crate::Error::numerical(
        "mesh generator",
        "not implemented yet",
    ))
}
