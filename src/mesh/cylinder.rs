//! The lab-benchmark cylinder (docs/model.md §6): an aluminium-foam cylinder of diameter 40 mm and
//! height 30 mm with a cannula entering along the axis from the top face.
//!
//! Geometry (z = 0 bottom, z = H top, axis x = y = 0): the cannula is a **hole** of radius
//! `r_c = cannula_diameter_m / 2` from the top face down to the tip plane `z_t = H − tip_depth_m`.
//! Its wall is tagged `cannula_wall`; the disk of radius `r_c` at `z_t` (the tip opening) is
//! tagged `inlet`. Exact volume `π R² H − π r_c² · tip_depth`.
//!
//! Layout (O-grid / butterfly) in the xy-plane, extruded in z:
//! - a central block of `n_s × n_s` cells, the square of half-side `b = r_c / 2` blended halfway
//!   towards the circle through its corners (elliptical square-to-disk map, weight ½);
//! - an inner ring of `n_i` cells from the block boundary to the circle `r = r_c`;
//! - an outer ring of `n_r` cells from `r_c` to `R`, graded geometrically towards the cannula:
//!   `r_m = r_c (R/r_c)^{m/n_r}` (cells stay roughly square: Δr ≈ r Δθ);
//! - `4 n_s` cells around, uniform in angle; vertices on the circles `r_c`, …, `R` lie exactly
//!   on them (the boundary is a polygon, so volume and areas converge at second order).
//!
//! Below the tip every layer holds the full disk (block + both rings); above the tip only the
//! outer ring (the hole `r < r_c` is excluded). Level 0: `n_s = 4, n_i = 1, n_r = 9` and 16
//! layers split between below/above the tip in proportion to their heights (8 + 8 at the default
//! mid-height tip): `(16 + 16 + 144) · 8 + 144 · 8 = 2560` cells, close to the 2540 of the
//! source paper. Level k multiplies every count by `2^k` (×8 cells per level).
//!
//! Ring cells have their local ξ axis radially outward, η counter-clockwise, ζ up, so local
//! face 0 faces the axis, 1 faces outwards, 4 down and 5 up.

#![allow(clippy::needless_range_loop)] // index loops mirror the tensor notation

use super::hex_mesh::{BoundaryFace, HexMesh};
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// Boundary tags of the benchmark cylinder, in tag-id order.
pub const CYLINDER_TAGS: [&str; 5] = ["outer_side", "top", "bottom", "cannula_wall", "inlet"];

/// Parameters of [`benchmark_cylinder`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CylinderSpec {
    /// Refinement level k: every direction refined by `2^k` (0..=4).
    pub level: u32,
    /// Cylinder diameter `D = 2R` \[m\] (benchmark: 0.040).
    pub diameter_m: f64,
    /// Cylinder height `H` \[m\] (benchmark: 0.030).
    pub height_m: f64,
    /// Cannula outer diameter `2 r_c` \[m\] (default 3.0e-3, an 11 G vertebroplasty cannula, docs/model.md §6).
    pub cannula_diameter_m: f64,
    /// Depth of the cannula tip below the top face \[m\] (default `H/2`, mid-height).
    pub tip_depth_m: f64,
}

impl Default for CylinderSpec {
    fn default() -> Self {
        CylinderSpec {
            level: 0,
            diameter_m: 0.040,
            height_m: 0.030,
            cannula_diameter_m: 3.0e-3,
            tip_depth_m: 0.015,
        }
    }
}

impl CylinderSpec {
    /// Exact volume of the body `π R² H − π r_c² · tip_depth` \[m³\].
    pub fn exact_volume_m3(&self) -> f64 {
        let r = 0.5 * self.diameter_m;
        let rc = 0.5 * self.cannula_diameter_m;
        PI * r * r * self.height_m - PI * rc * rc * self.tip_depth_m
    }

    fn check(&self) -> Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(
                    name,
                    v,
                    "a finite positive length in metres",
                ))
            }
        };
        pos("diameter_m", self.diameter_m)?;
        pos("height_m", self.height_m)?;
        pos("cannula_diameter_m", self.cannula_diameter_m)?;
        pos("tip_depth_m", self.tip_depth_m)?;
        if self.cannula_diameter_m > 0.25 * self.diameter_m {
            return Err(Error::invalid(
                "cannula_diameter_m",
                self.cannula_diameter_m,
                format!(
                    "at most a quarter of the cylinder diameter ({} m)",
                    self.diameter_m
                ),
            ));
        }
        if self.tip_depth_m >= self.height_m {
            return Err(Error::invalid(
                "tip_depth_m",
                self.tip_depth_m,
                format!(
                    "a depth below the top face, less than the height {} m",
                    self.height_m
                ),
            ));
        }
        if self.level > 4 {
            return Err(Error::invalid(
                "level",
                self.level,
                "0..=4 (level 4 has 10.5 million cells)",
            ));
        }
        Ok(())
    }
}

/// Generate the benchmark cylinder (module docs); tags [`CYLINDER_TAGS`], material 0.
/// Errors: a non-positive or non-finite length, a cannula wider than a quarter of the
/// cylinder, a tip at or below the bottom, a level above 4.
pub fn benchmark_cylinder(spec: &CylinderSpec) -> Result<HexMesh> {
    spec.check()?;
    let k = 1usize << spec.level;
    let (ns, ni, nr) = (4 * k, k, 9 * k);
    let big_r = 0.5 * spec.diameter_m;
    let rc = 0.5 * spec.cannula_diameter_m;
    let h = spec.height_m;
    let z_tip = h - spec.tip_depth_m;
    let layers0 = 16usize;
    let below0 = ((layers0 as f64 * z_tip / h).round() as usize).clamp(1, layers0 - 1);
    let (nzb, nza) = (below0 * k, (layers0 - below0) * k);
    let nz = nzb + nza;
    let n_around = 4 * ns;
    let n_rad = ni + nr;

    // --- 2D vertices: central block (i, j), then rings (m = 1..=n_rad, a = 0..n_around).
    let b = 0.5 * rc;
    let w = 0.5;
    let block_id = |i: usize, j: usize| i + (ns + 1) * j;
    let mut p2: Vec<[f64; 2]> = Vec::with_capacity((ns + 1) * (ns + 1) + n_rad * n_around);
    for j in 0..=ns {
        for i in 0..=ns {
            let u = -1.0 + 2.0 * i as f64 / ns as f64;
            let v = -1.0 + 2.0 * j as f64 / ns as f64;
            let eu = u * (2.0 - v * v).sqrt();
            let ev = v * (2.0 - u * u).sqrt();
            p2.push([b * ((1.0 - w) * u + w * eu), b * ((1.0 - w) * v + w * ev)]);
        }
    }
    // Block boundary vertex at circumferential index a (counter-clockwise from the corner at −45°).
    let boundary_id = |a: usize| {
        let a = a % n_around;
        let (i, j) = if a <= ns {
            (ns, a)
        } else if a <= 2 * ns {
            (2 * ns - a, ns)
        } else if a <= 3 * ns {
            (0, 3 * ns - a)
        } else {
            (a - 3 * ns, 0)
        };
        block_id(i, j)
    };
    let ring_base = p2.len();
    let ring_id = |m: usize, a: usize| {
        if m == 0 {
            boundary_id(a)
        } else {
            ring_base + (m - 1) * n_around + a % n_around
        }
    };
    for m in 1..=n_rad {
        for a in 0..n_around {
            let theta = -0.25 * PI + 2.0 * PI * a as f64 / n_around as f64;
            let (c, s) = (theta.cos(), theta.sin());
            if m <= ni {
                let t = m as f64 / ni as f64;
                let q = p2[boundary_id(a)];
                p2.push([(1.0 - t) * q[0] + t * rc * c, (1.0 - t) * q[1] + t * rc * s]);
            } else {
                let r = rc * (big_r / rc).powf((m - ni) as f64 / nr as f64);
                p2.push([r * c, r * s]);
            }
        }
    }
    // --- 2D quads (counter-clockwise seen from +z); `ring` = Some(m) for ring cells.
    struct Quad {
        v: [usize; 4],
        core: bool,
        ring: Option<usize>,
    }
    let mut quads = Vec::with_capacity(ns * ns + n_rad * n_around);
    for j in 0..ns {
        for i in 0..ns {
            quads.push(Quad {
                v: [
                    block_id(i, j),
                    block_id(i + 1, j),
                    block_id(i + 1, j + 1),
                    block_id(i, j + 1),
                ],
                core: true,
                ring: None,
            });
        }
    }
    for m in 0..n_rad {
        for a in 0..n_around {
            quads.push(Quad {
                v: [
                    ring_id(m, a),
                    ring_id(m + 1, a),
                    ring_id(m + 1, a + 1),
                    ring_id(m, a + 1),
                ],
                core: m < ni,
                ring: Some(m),
            });
        }
    }
    // --- Extrusion.
    let n2 = p2.len();
    let z_of = |l: usize| {
        if l <= nzb {
            z_tip * l as f64 / nzb as f64
        } else {
            z_tip + (h - z_tip) * (l - nzb) as f64 / nza as f64
        }
    };
    let mut vertices = Vec::with_capacity(n2 * (nz + 1));
    for l in 0..=nz {
        let z = z_of(l);
        vertices.extend(p2.iter().map(|p| [p[0], p[1], z]));
    }
    let [t_outer, t_top, t_bottom, t_wall, t_inlet] = [0u32, 1, 2, 3, 4];
    let mut cells = Vec::new();
    let mut boundary_faces = Vec::new();
    for l in 0..nz {
        for q in &quads {
            if q.core && l >= nzb {
                continue; // the cannula hole
            }
            let c = cells.len();
            let lo = n2 * l;
            let hi = n2 * (l + 1);
            cells.push([
                q.v[0] + lo,
                q.v[1] + lo,
                q.v[2] + lo,
                q.v[3] + lo,
                q.v[0] + hi,
                q.v[1] + hi,
                q.v[2] + hi,
                q.v[3] + hi,
            ]);
            let mut tag = |local_face: u8, tag: u32| {
                boundary_faces.push(BoundaryFace {
                    cell: c,
                    local_face,
                    tag,
                })
            };
            if l == 0 {
                tag(4, t_bottom);
            }
            if l + 1 == nz {
                tag(5, t_top);
            }
            if q.core && l + 1 == nzb {
                tag(5, t_inlet);
            }
            if q.ring == Some(n_rad - 1) {
                tag(1, t_outer);
            }
            if q.ring == Some(ni) && l >= nzb {
                tag(0, t_wall);
            }
        }
    }
    let mut mesh = HexMesh {
        vertices,
        material: vec![0; cells.len()],
        cells,
        boundary_faces,
        tag_names: CYLINDER_TAGS.iter().map(|s| s.to_string()).collect(),
    };
    mesh.remove_unused_vertices();
    mesh.validate()?;
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level0_counts() {
        let m = benchmark_cylinder(&CylinderSpec::default()).unwrap();
        assert_eq!(m.cells.len(), 2560); // module docs: (16 + 16 + 144)·8 + 144·8
        let counts = m.tag_face_counts();
        // outer_side 16 around × 16 layers, top 144, bottom 176, wall 16 × 8, inlet 32.
        assert_eq!(counts, vec![256, 144, 176, 128, 32]);
    }

    #[test]
    fn bad_spec_named() {
        let s = CylinderSpec {
            tip_depth_m: 0.03,
            ..Default::default()
        };
        assert!(benchmark_cylinder(&s)
            .unwrap_err()
            .to_string()
            .contains("tip_depth_m"));
        let s = CylinderSpec {
            cannula_diameter_m: 0.02,
            ..Default::default()
        };
        assert!(benchmark_cylinder(&s)
            .unwrap_err()
            .to_string()
            .contains("cannula_diameter_m"));
        let s = CylinderSpec {
            level: 5,
            ..Default::default()
        };
        assert!(benchmark_cylinder(&s)
            .unwrap_err()
            .to_string()
            .contains("level"));
    }
}
