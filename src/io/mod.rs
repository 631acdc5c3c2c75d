//! Output: VTU meshes with fields, PVD time series, atomic file writes.
//!
//! | file | defines |
//! |---|---|
//! | `atomic` | [`write_atomic`]: temp file + rename, used by every writer |
//! | `vtu` | [`write_vtu`], [`FieldData`]: ASCII VTK unstructured grid (hex8) |
//! | `pvd` | [`PvdWriter`]: ParaView time-series collection |
//! | `csv_table` | [`CsvTable`]: CSV text of a table of formatted cells |

pub mod atomic;
pub mod csv_table;
pub mod pvd;
pub mod vtu;

pub use atomic::write_atomic;
pub use csv_table::CsvTable;
pub use pvd::PvdWriter;
pub use vtu::{write_vtu, FieldData};
