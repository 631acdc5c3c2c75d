//! One-cell-thick column along x: the 1D (Buckley–Leverett, Terzaghi) test geometry.

use super::hex_mesh::HexMesh;
use super::structured_box::structured_box;
use crate::error::{Error, Result};

/// `n × 1 × 1` hexahedral column `[0, length_m] × [0, width_m]²` along x, tags as
/// [`super::structured_box::BOX_TAGS`] (`x_min` inflow end, `x_max` outflow end, the other four
/// the lateral walls). With no-flow lateral walls and x-only data the box scheme on it
/// reproduces the 1D scheme (math-reference §4.4).
pub fn column(n: usize, length_m: f64, width_m: f64) -> Result<HexMesh> {
    if n == 0 {
        return Err(Error::invalid("n (column cells)", n, "at least 1"));
    }
    if !(length_m.is_finite() && length_m > 0.0) {
        return Err(Error::invalid(
            "length_m",
            length_m,
            "a finite positive length in metres",
        ));
    }
    if !(width_m.is_finite() && width_m > 0.0) {
        return Err(Error::invalid(
            "width_m",
            width_m,
            "a finite positive length in metres",
        ));
    }
    structured_box([n, 1, 1], [length_m, width_m, width_m])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_shape() {
        let m = column(10, 1.0, 0.01).unwrap();
        assert_eq!(m.cells.len(), 10);
        assert_eq!(m.vertices.len(), 44);
        assert_eq!(m.tag_face_counts(), vec![1, 1, 10, 10, 10, 10]);
        assert!(column(0, 1.0, 0.1)
            .unwrap_err()
            .to_string()
            .contains("n (column cells)"));
        assert!(column(3, -1.0, 0.1)
            .unwrap_err()
            .to_string()
            .contains("length_m"));
    }
}
