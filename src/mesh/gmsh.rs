//! (in progress)
use super::hex_mesh::HexMesh;
/// (in progress)
pub fn read_msh(_path: &std::path::Path) -> crate::Result<HexMesh> {
    Err(crate::Error::numerical(
        "mesh generator",
        "not implemented yet",
    ))
}
