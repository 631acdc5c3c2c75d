//! Reading a finished run back: `history.csv`, `summary.json`, the VTU snapshots listed in
//! `fields.pvd` (ASCII, written by [`vertebrox::io::vtu`]), and the cloud metrics of docs/model.md §7.

use std::path::{Path, PathBuf};
use vertebrox::error::{Error, Result};

/// One row of `history.csv` (SI units; the columns used here).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HistoryPoint {
    /// Time t \[s\].
    pub t_s: f64,
    /// Mean pore pressure on the inlet face p_inlet \[Pa\].
    pub inlet_pressure_pa: f64,
    /// Tube-flow pressure loss of syringe + cannula Δp_device \[Pa\].
    pub device_pressure_pa: f64,
    /// Injection force F = A_plunger (p_inlet + Δp_device) \[N\].
    pub injection_force_n: f64,
}

fn input_err(file: &Path, location: impl Into<String>, message: impl Into<String>) -> Error {
    Error::Input {
        file: file.to_path_buf(),
        location: location.into(),
        message: message.into(),
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Read `history.csv` (header row naming the columns; see `simulation::outputs`).
pub fn read_history(path: &Path) -> Result<Vec<HistoryPoint>> {
    let text = read(path)?;
    let mut reader = csv::ReaderBuilder::new()
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| input_err(path, "line 1", format!("expected a CSV header: {e}")))?
        .clone();
    if header.is_empty() {
        return Err(input_err(
            path,
            "line 1",
            "empty file, expected a CSV header",
        ));
    }
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| input_err(path, "line 1", format!("no column '{name}'")))
    };
    let (ct, cp, cd, cf) = (
        col("t_s")?,
        col("inlet_pressure_pa")?,
        col("device_pressure_pa")?,
        col("injection_force_n")?,
    );
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| input_err(path, "CSV", format!("not a CSV table: {e}")))?;
        let line = record.position().map_or(0, |p| p.line());
        if record.iter().all(|c| c.trim().is_empty()) {
            continue;
        }
        let num = |c: usize| -> Result<f64> {
            record
                .get(c)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    input_err(
                        path,
                        format!("line {line}"),
                        format!("column {} is not a finite number", c + 1),
                    )
                })
        };
        rows.push(HistoryPoint {
            t_s: num(ct)?,
            inlet_pressure_pa: num(cp)?,
            device_pressure_pa: num(cd)?,
            injection_force_n: num(cf)?,
        });
    }
    Ok(rows)
}

/// Read `summary.json` as a JSON value.
pub fn read_summary(path: &Path) -> Result<serde_json::Value> {
    let text = read(path)?;
    serde_json::from_str(&text).map_err(|e| input_err(path, "JSON", e.to_string()))
}

/// A number from a summary (error naming the key when missing).
pub fn summary_f64(summary: &serde_json::Value, key: &str, path: &Path) -> Result<f64> {
    summary
        .get(key)
        .and_then(|v| v.as_f64())
        .ok_or_else(|| input_err(path, format!("key {key}"), "missing or not a number"))
}

/// The snapshots of `fields.pvd`: (time \[s\], VTU path), in file order.
pub fn read_pvd(path: &Path) -> Result<Vec<(f64, PathBuf)>> {
    let text = read(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if !line.contains("<DataSet") {
            continue;
        }
        let attr = |name: &str| -> Option<&str> {
            let key = format!("{name}=\"");
            let start = line.find(&key)? + key.len();
            let len = line[start..].find('"')?;
            Some(&line[start..start + len])
        };
        let t = attr("timestep").and_then(|s| s.parse::<f64>().ok());
        let file = attr("file");
        match (t, file) {
            (Some(t), Some(f)) => out.push((t, dir.join(f))),
            _ => {
                return Err(input_err(
                    path,
                    format!("line {}", i + 1),
                    "DataSet without timestep or file attribute",
                ))
            }
        }
    }
    Ok(out)
}

/// The arrays of one VTU snapshot that the reproduction uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Vertex coordinates \[m\].
    pub points: Vec<[f64; 3]>,
    /// Cement saturation s^C per vertex \[-\].
    pub cement_saturation: Vec<f64>,
    /// Cement viscosity per cell \[Pa s\] (empty when the file has none).
    pub cement_viscosity_pa_s: Vec<f64>,
    /// Cell connectivity (8 vertices per hexahedron).
    pub cells: Vec<[usize; 8]>,
}

fn data_array(text: &str, name: &str, path: &Path) -> Result<Option<Vec<f64>>> {
    let key = format!("Name=\"{name}\"");
    let Some(at) = text.find(&key) else {
        return Ok(None);
    };
    let body_start = at
        + text[at..]
            .find('>')
            .ok_or_else(|| input_err(path, format!("DataArray {name}"), "unterminated tag"))?
        + 1;
    let body_len = text[body_start..]
        .find("</DataArray>")
        .ok_or_else(|| input_err(path, format!("DataArray {name}"), "no closing tag"))?;
    text[body_start..body_start + body_len]
        .split_ascii_whitespace()
        .map(|s| {
            s.parse::<f64>().map_err(|_| {
                input_err(
                    path,
                    format!("DataArray {name}"),
                    format!("'{s}' is not a number"),
                )
            })
        })
        .collect::<Result<Vec<f64>>>()
        .map(Some)
}

/// Read a snapshot written by [`vertebrox::io::vtu::write_vtu`].
pub fn read_snapshot(path: &Path) -> Result<Snapshot> {
    let text = read(path)?;
    let need = |name: &str| -> Result<Vec<f64>> {
        data_array(&text, name, path)?
            .ok_or_else(|| input_err(path, format!("DataArray {name}"), "missing"))
    };
    let p = need("Points")?;
    let conn = need("connectivity")?;
    let points: Vec<[f64; 3]> = p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let cells = conn
        .chunks_exact(8)
        .map(|c| {
            let mut a = [0usize; 8];
            for (k, v) in c.iter().enumerate() {
                a[k] = *v as usize;
            }
            a
        })
        .collect();
    Ok(Snapshot {
        cement_saturation: need("cement_saturation")?,
        cement_viscosity_pa_s: data_array(&text, "cement_viscosity_pa_s", path)?
            .unwrap_or_default(),
        points,
        cells,
    })
}

/// Cloud metrics of a cement saturation field (docs/model.md §7 marrow study).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CloudMetrics {
    /// Bulk volume of the vertices' control volumes with s^C > 0.9 \[m³\].
    pub saturated_volume_m3: f64,
    /// Farthest distance from the injection point of a vertex with s^C > 0.01 \[m\].
    pub reach_m: f64,
    /// Cement volume Σ n^F V_i s^C_i divided by the pore volume reached Σ n^F V_i [s^C_i > 0.01]
    /// \[-\]: 1 for a compact, saturated cloud, small for a diffuse one.
    pub filling_ratio: f64,
    /// Bulk volume reached (s^C > 0.01) \[m³\].
    pub reached_volume_m3: f64,
    /// Share of the cement held in control volumes with s^C > 0.9 \[-\] (1: all cement sits in
    /// saturated pores; the front's partly filled boxes hold the rest).
    pub saturated_cement_fraction: f64,
}

/// Threshold of s^C above which a vertex counts as reached by cement.
pub const REACHED_THRESHOLD: f64 = 0.01;

/// Cloud metrics from vertex saturations, the vertices' control volumes `box_volume_m3`
/// (lumped mass, as in the balance) and the injection point.
pub fn cloud_metrics(
    snapshot: &Snapshot,
    box_volume_m3: &[f64],
    injection_point_m: [f64; 3],
) -> CloudMetrics {
    let mut sat = 0.0;
    let mut reached = 0.0;
    let mut cement = 0.0;
    let mut reach: f64 = 0.0;
    let mut cement_saturated = 0.0;
    for ((x, s), v) in snapshot
        .points
        .iter()
        .zip(&snapshot.cement_saturation)
        .zip(box_volume_m3)
    {
        if *s > 0.9 {
            sat += v;
            cement_saturated += v * s;
        }
        if *s > REACHED_THRESHOLD {
            reached += v;
            cement += v * s;
            let d = ((x[0] - injection_point_m[0]).powi(2)
                + (x[1] - injection_point_m[1]).powi(2)
                + (x[2] - injection_point_m[2]).powi(2))
            .sqrt();
            reach = reach.max(d);
        }
    }
    CloudMetrics {
        saturated_volume_m3: sat,
        reach_m: reach,
        filling_ratio: if reached > 0.0 { cement / reached } else { 0.0 },
        reached_volume_m3: reached,
        saturated_cement_fraction: if cement > 0.0 {
            cement_saturated / cement
        } else {
            0.0
        },
    }
}

/// Cement saturation along the x axis through `origin`: the vertices within `tol_m` of that
/// line, sorted by x, as (x − origin_x \[m\], s^C).
pub fn profile_x(snapshot: &Snapshot, origin: [f64; 3], tol_m: f64) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = snapshot
        .points
        .iter()
        .zip(&snapshot.cement_saturation)
        .filter(|(x, _)| (x[1] - origin[1]).abs() <= tol_m && (x[2] - origin[2]).abs() <= tol_m)
        .map(|(x, s)| (x[0] - origin[0], *s))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// Cement saturation along the z axis through `origin` (cylinder axis), as (z − origin_z, s^C).
pub fn profile_z(snapshot: &Snapshot, origin: [f64; 3], tol_m: f64) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = snapshot
        .points
        .iter()
        .zip(&snapshot.cement_saturation)
        .filter(|(x, _)| (x[0] - origin[0]).abs() <= tol_m && (x[1] - origin[1]).abs() <= tol_m)
        .map(|(x, s)| (x[2] - origin[2], *s))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    v
}

/// Statistics of the cement viscosity over the cells whose mean vertex s^C exceeds `s_min`:
/// (median, 10th percentile, 90th percentile) \[Pa s\]; None when no cell qualifies.
pub fn cement_viscosity_stats(snapshot: &Snapshot, s_min: f64) -> Option<(f64, f64, f64)> {
    if snapshot.cement_viscosity_pa_s.len() != snapshot.cells.len() {
        return None;
    }
    let mut v: Vec<f64> = snapshot
        .cells
        .iter()
        .zip(&snapshot.cement_viscosity_pa_s)
        .filter(|(c, _)| {
            c.iter()
                .map(|&i| snapshot.cement_saturation[i])
                .sum::<f64>()
                / 8.0
                > s_min
        })
        .map(|(_, m)| *m)
        .filter(|m| m.is_finite())
        .collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let q = |f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    Some((q(0.5), q(0.1), q(0.9)))
}
