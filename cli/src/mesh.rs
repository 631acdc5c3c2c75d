//! `vertebrox mesh`: generate (or read) a hexahedral mesh, precompute its box-method geometry,
//! report it and optionally write it as VTU.
//!
//! ```text
//! vertebrox mesh cylinder --level 1 --out cylinder.vtu
//! vertebrox mesh box --cells 100,100,100 --size 1,1,1 --json
//! vertebrox mesh box --cells 8,8,8 --size 0.01,0.01,0.01 --perturb 0.2 --seed 3 --out box.vtu
//! vertebrox mesh gmsh part.msh --json
//! ```
//!
//! With `--json` one JSON object is printed:
//! `{"cells", "vertices", "volume_m3", "min_det_j", "tags": {name: {"faces", "area_m2"}}, "seconds": {…}}`
//! (SI units; `volume_m3` = Σ box volumes, `min_det_j` over cell corners and centres, reference
//! cell `[0,1]³`, so in m³).

use std::path::PathBuf;
use std::time::Instant;
use vertebrox::error::{Error, Result};
use vertebrox::fe::BoxGeometry;
use vertebrox::io::{write_vtu, FieldData};
use vertebrox::mesh::{
    benchmark_cylinder, perturb_interior, read_msh, structured_box, CylinderSpec,
};

/// Command-line arguments of `vertebrox mesh`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    kind: Kind,
}

#[derive(Debug, clap::Subcommand)]
enum Kind {
    /// Lab-benchmark cylinder (40 mm × 30 mm) with a cannula hole from the top face.
    Cylinder(CylinderArgs),
    /// Structured box [0, LX] × [0, LY] × [0, LZ], optionally with perturbed interior vertices.
    Box(BoxArgs),
    /// Read a Gmsh MSH 4.1 ASCII hexahedral mesh and report it.
    Gmsh(GmshArgs),
}

#[derive(Debug, clap::Args)]
struct Output {
    /// Write the mesh (material per cell, box volume per vertex) as VTU to this file.
    #[arg(long, value_name = "FILE.vtu")]
    out: Option<PathBuf>,
    /// Print one JSON object instead of a human summary.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, clap::Args)]
struct CylinderArgs {
    /// Refinement level k (every direction × 2^k; level 0 ≈ 2540 cells).
    #[arg(long, default_value_t = 0)]
    level: u32,
    /// Cannula outer diameter [m].
    #[arg(
        long,
        value_name = "D",
        default_value_t = 3.0e-3,
        allow_hyphen_values = true
    )]
    cannula_diameter: f64,
    /// Depth of the cannula tip below the top face [m] (default: mid-height, 0.015).
    #[arg(
        long,
        value_name = "Z",
        default_value_t = 0.015,
        allow_hyphen_values = true
    )]
    tip_depth: f64,
    #[command(flatten)]
    output: Output,
}

#[derive(Debug, clap::Args)]
struct BoxArgs {
    /// Cells per direction, NX,NY,NZ.
    #[arg(long, value_name = "NX,NY,NZ")]
    cells: String,
    /// Box size, LX,LY,LZ [m].
    #[arg(long, value_name = "LX,LY,LZ")]
    size: String,
    /// Perturb interior vertices by up to this fraction of the local edge length (0 ≤ A < 0.25).
    #[arg(long, value_name = "A", allow_hyphen_values = true)]
    perturb: Option<f64>,
    /// Seed of the perturbation.
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    output: Output,
}

#[derive(Debug, clap::Args)]
struct GmshArgs {
    /// MSH 4.1 ASCII file.
    file: PathBuf,
    #[command(flatten)]
    output: Output,
}

fn parse_triple<T: std::str::FromStr>(flag: &str, s: &str, expected: &str) -> Result<[T; 3]> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || Error::invalid(flag, s, format!("three comma-separated {expected}"));
    if parts.len() != 3 {
        return Err(bad());
    }
    let v: Vec<T> = parts
        .iter()
        .map(|p| p.parse::<T>().map_err(|_| bad()))
        .collect::<Result<_>>()?;
    let mut it = v.into_iter();
    Ok([it.next().unwrap(), it.next().unwrap(), it.next().unwrap()])
}

/// Run `vertebrox mesh`.
pub fn run(args: &Args) -> Result<()> {
    let t0 = Instant::now();
    let (mesh, output, what) = match &args.kind {
        Kind::Cylinder(a) => {
            let spec = CylinderSpec {
                level: a.level,
                cannula_diameter_m: a.cannula_diameter,
                tip_depth_m: a.tip_depth,
                ..CylinderSpec::default()
            };
            let m = benchmark_cylinder(&spec).map_err(rename_cylinder_param)?;
            (
                m,
                &a.output,
                format!("benchmark cylinder, level {}", a.level),
            )
        }
        Kind::Box(a) => {
            let cells: [usize; 3] = parse_triple("--cells", &a.cells, "positive integers")?;
            let size: [f64; 3] = parse_triple("--size", &a.size, "lengths in metres")?;
            let mut m = structured_box(cells, size).map_err(|e| match e {
                Error::InvalidParameter {
                    value,
                    expected,
                    name,
                } => Error::invalid(
                    if name.starts_with("cells") {
                        "--cells"
                    } else {
                        "--size"
                    },
                    value,
                    expected,
                ),
                other => other,
            })?;
            if let Some(amp) = a.perturb {
                if !(0.0..0.25).contains(&amp) {
                    return Err(Error::invalid("--perturb", amp, "a fraction in [0, 0.25)"));
                }
                perturb_interior(&mut m, amp, a.seed);
                m.validate()?;
            }
            (m, &a.output, format!("box {}", a.cells))
        }
        Kind::Gmsh(a) => (read_msh(&a.file)?, &a.output, a.file.display().to_string()),
    };
    let t_mesh = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let geom = BoxGeometry::new(&mesh)?;
    let t_geom = t1.elapsed().as_secs_f64();
    let volume: f64 = geom.box_volume.iter().sum();
    let min_det_j = mesh.min_det_j();
    let counts = mesh.tag_face_counts();
    let mut t_write = 0.0;
    if let Some(path) = &output.out {
        let t2 = Instant::now();
        let material: Vec<f64> = mesh.material.iter().map(|&m| m as f64).collect();
        write_vtu(
            path,
            &mesh,
            &[("box_volume_m3", FieldData::Scalar(&geom.box_volume))],
            &[("material", FieldData::Scalar(&material))],
        )?;
        t_write = t2.elapsed().as_secs_f64();
    }
    if output.json {
        let mut tags = serde_json::Map::new();
        for (t, name) in mesh.tag_names.iter().enumerate() {
            tags.insert(
                name.clone(),
                serde_json::json!({"faces": counts[t], "area_m2": geom.tag_area(t as u32)}),
            );
        }
        let j = serde_json::json!({
            "cells": mesh.cells.len(),
            "vertices": mesh.vertices.len(),
            "volume_m3": volume,
            "min_det_j": min_det_j,
            "tags": tags,
            "seconds": {"mesh": t_mesh, "geometry": t_geom, "write": t_write},
        });
        outln!("{j}");
    } else {
        let (lo, hi) = mesh.bounding_box();
        outln!("mesh: {what}");
        outln!(
            "  {} cells, {} vertices, volume {volume:.6e} m³, min det J {min_det_j:.3e} m³",
            mesh.cells.len(),
            mesh.vertices.len()
        );
        outln!(
            "  bounding box [{:.4e}, {:.4e}, {:.4e}] – [{:.4e}, {:.4e}, {:.4e}] m",
            lo[0],
            lo[1],
            lo[2],
            hi[0],
            hi[1],
            hi[2]
        );
        for (t, name) in mesh.tag_names.iter().enumerate() {
            outln!(
                "  tag {name:<14} {:>8} faces, area {:.6e} m²",
                counts[t],
                geom.tag_area(t as u32)
            );
        }
        outln!("  time: mesh {t_mesh:.3} s, geometry {t_geom:.3} s");
        if let Some(path) = &output.out {
            outln!("  written to {}", path.display());
        }
    }
    Ok(())
}

/// Map the generator's parameter names to the CLI flags the user typed.
fn rename_cylinder_param(e: Error) -> Error {
    match e {
        Error::InvalidParameter {
            name,
            value,
            expected,
        } => {
            let flag = match name.as_str() {
                "cannula_diameter_m" => "--cannula-diameter".to_string(),
                "tip_depth_m" => "--tip-depth".to_string(),
                "level" => "--level".to_string(),
                _ => name,
            };
            Error::InvalidParameter {
                name: flag,
                value,
                expected,
            }
        }
        other => other,
    }
}
