//! Hexahedral meshes: the mesh type, generators and Gmsh input.
//!
//! | file | defines |
//! |---|---|
//! | `hex_mesh` | [`HexMesh`], [`BoundaryFace`]: vertices, hex8 cells (VTK order), tags |
//! | `structured_box` | [`fn@structured_box`], [`perturb_interior`] (seeded distortion) |
//! | `column` | [`fn@column`]: n × 1 × 1 column along x |
//! | `cylinder` | [`benchmark_cylinder`], [`CylinderSpec`]: the lab-benchmark O-grid with cannula |
//! | `gmsh` | [`read_msh`]: MSH 4.1 ASCII hexahedral meshes with physical groups |

pub mod column;
pub mod cylinder;
pub mod gmsh;
pub mod hex_mesh;
pub mod structured_box;

pub use column::column;
pub use cylinder::{benchmark_cylinder, CylinderSpec};
pub use gmsh::read_msh;
pub use hex_mesh::{BoundaryFace, HexMesh};
pub use structured_box::{perturb_interior, structured_box, SplitMix64, BOX_TAGS};
