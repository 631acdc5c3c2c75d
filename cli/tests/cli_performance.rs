//! `vertebrox performance --quick` writes the report files with the documented fields (no
//! timing asserts: wall times depend on the machine and its load).

use std::process::Command;

#[path = "../../tests/common/mod.rs"]
mod common;

#[test]
fn quick_performance_report_has_its_fields_and_figure() {
    // The report runs FiPy from the pinned reference environment: build it first, so that the
    // FiPy side is always measured here (never skipped).
    common::python_reference();
    let dir = std::env::temp_dir().join(format!("vertebrox-performance-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_vertebrox"))
        .args(["performance", "--quick", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "exit {:?}\n{}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("performance.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["quick"], true);
    assert_eq!(v["command"], "vertebrox performance --quick");
    let m = &v["machine"];
    assert!(m["logical_cpus"].as_u64().unwrap() >= 1);
    assert!(m["memory_total_bytes"].as_u64().unwrap() > 0);
    assert!(m["triad_bandwidth_bytes_per_s"].as_f64().unwrap() > 0.0);
    assert!(!m["cpu_model"].as_str().unwrap().is_empty());
    assert!(!m["date_utc"].as_str().unwrap().is_empty());

    // Work–precision: vertebrox at both quick levels; the L1 error falls under refinement
    // (first-order upwind scheme: the error roughly halves from 100 to 200 cells).
    let pts = v["work_precision"]["points"].as_array().unwrap();
    let vx: Vec<f64> = pts
        .iter()
        .filter(|p| p["code"] == "vertebrox")
        .map(|p| p["l1_error_m"].as_f64().unwrap())
        .collect();
    assert_eq!(vx.len(), 2);
    assert!(vx[1] < vx[0], "L1 error must fall with refinement: {vx:?}");
    // The hexahedral column alongside: the same discrete equations (four vertices per
    // station), each step solved to a scaled update of 1e-11, so its saturations agree with
    // the 1D ones far below 1e-10 (measured 5e-15 at 100 cells) and so do the L1 errors.
    let hex: Vec<&serde_json::Value> = pts
        .iter()
        .filter(|p| p["code"] == "vertebrox-hexahedral")
        .collect();
    assert_eq!(hex.len(), 2);
    for (h, e) in hex.iter().zip(&vx) {
        let d = h["max_difference_to_1d"].as_f64().unwrap();
        assert!(d <= 1e-10, "hexahedral vs 1D: {d:e}");
        assert!((h["l1_error_m"].as_f64().unwrap() - e).abs() <= 1e-10);
    }
    // FiPy ran at both levels (the reference environment exists, see above).
    let fipy = pts.iter().filter(|p| p["code"] == "FiPy").count();
    assert_eq!(fipy, 2, "FiPy note: {}", v["work_precision"]["fipy_note"]);

    // Time-step study: the quick plan's Courant numbers 0.5, 1, 2 at 100 cells. Implicit
    // Euler's numerical diffusion grows with the step, so the L1 error must grow with the
    // Courant number; t_end is fixed, so doubling it halves the nominal steps (ceil rounding:
    // ±1), which the accepted steps match unless a step was retried in halves.
    let cfl = v["buckley_leverett_cfl"].as_array().unwrap();
    assert_eq!(cfl.len(), 3);
    let get = |p: &serde_json::Value, k: &str| p[k].as_f64().unwrap();
    for w in cfl.windows(2) {
        assert!(get(&w[1], "cfl") > get(&w[0], "cfl"));
        assert!(
            get(&w[1], "l1_error_m") > get(&w[0], "l1_error_m"),
            "L1 error must grow with the Courant number: {cfl:?}"
        );
        let (s0, s1) = (get(&w[0], "steps"), get(&w[1], "steps"));
        if get(&w[0], "rejected_steps") == 0.0 && get(&w[1], "rejected_steps") == 0.0 {
            assert!((s0 / 2.0 - s1).abs() <= 1.0, "steps {s0} -> {s1}");
        }
    }
    for p in cfl {
        assert_eq!(p["cells"], 100);
        assert!(p["newton_iterations"].as_u64().unwrap() >= p["steps"].as_u64().unwrap());
    }

    // FiPy at the time-step table's most accurate point (no quick point reaches the target
    // error): 100 cells, CFL 0.5. The two codes' schemes agree to the solvers' tolerances on
    // cells shifted by h/2 (the cross-check's matched difference), so their L1 errors at the
    // same cells and step are close: within 5 % (measured 0.8 % apart here, 0.3 % at CFL 1).
    let f = &v["buckley_leverett_fipy_at_cfl"];
    assert_eq!(
        f["cells"], 100,
        "{}",
        v["buckley_leverett_fipy_at_cfl_note"]
    );
    assert_eq!(get(f, "cfl"), 0.5);
    let (lf, lv) = (get(f, "fipy_l1_error_m"), get(f, "vertebrox_l1_error_m"));
    assert!(
        (lf / lv - 1.0).abs() <= 0.05,
        "FiPy L1 {lf}, vertebrox {lv}"
    );
    eprintln!("FiPy at 100 cells, CFL 0.5: L1 {lf:.4e}, vertebrox {lv:.4e}");
    // The table's point, and marked as short of the target error (1.4e-3; at 100 cells the
    // L1 error is about 1e-2).
    let at_half = cfl.iter().find(|p| get(p, "cfl") == 0.5).unwrap();
    assert_eq!(lv, get(at_half, "l1_error_m"));
    assert_eq!(f["reaches_target_error"], false);

    // One time step over cell counts: the quick plan's 100 and 200 cells at the CFL-1 step of
    // 100 cells, so the same dt (the same nominal steps) at twice the Courant number, and
    // the same t_end: the 200-cell run's L1 error is smaller (finer cells at the same step;
    // measured 2.06e-2 and 1.63e-2).
    let fixed = v["buckley_leverett_fixed_dt"].as_array().unwrap();
    assert_eq!(fixed.len(), 2);
    assert_eq!(
        (fixed[0]["cells"].clone(), fixed[1]["cells"].clone()),
        (100.into(), 200.into())
    );
    assert_eq!((get(&fixed[0], "cfl"), get(&fixed[1], "cfl")), (1.0, 2.0));
    // t_end over the same whole number of steps: bitwise the same step.
    assert_eq!(get(&fixed[0], "dt_s"), get(&fixed[1], "dt_s"));
    assert!(
        get(&fixed[1], "l1_error_m") < get(&fixed[0], "l1_error_m"),
        "{fixed:?}"
    );
    // With and without the transport sweep (both tables): the same steps and errors (the two
    // reach the same solution of every step, to Newton's tolerances: L1 within 1e-11 m of
    // ~1e-2 m; the saturations of such runs agree to 1e-14), two Newton iterations per step with the sweep (the column's Newtonian guess is
    // the step's saturations), more without.
    for p in cfl.iter().chain(fixed) {
        assert_eq!(p["transport_sweep"], true, "{p}");
        let q = &p["without_sweep"];
        assert_eq!(q["transport_sweep"], false, "{p}");
        assert_eq!(q["without_sweep"], serde_json::Value::Null, "{p}");
        if get(q, "rejected_steps") == 0.0 {
            assert_eq!(get(p, "steps"), get(q, "steps"), "{p}");
            assert!(
                (get(p, "l1_error_m") - get(q, "l1_error_m")).abs() <= 1e-11,
                "{p}"
            );
        }
        assert_eq!(get(p, "newton_iterations"), 2.0 * get(p, "steps"), "{p}");
        assert!(
            get(q, "newton_iterations") > get(p, "newton_iterations"),
            "{p}"
        );
    }

    // Scaling: levels 0 and 1, rigid and coupled; the parallel assembly is bitwise
    // deterministic; level 0 has a Newton step.
    let rows = v["scaling"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    for r in rows {
        assert_eq!(r["assembly_bitwise_equal"], true);
        assert!(r["dofs"].as_u64().unwrap() > 0);
        assert!(r["assembly_1_thread_s"].as_f64().unwrap() > 0.0);
        assert!(r["assembly_throughput_bytes_per_s"].as_f64().unwrap() > 0.0);
        assert!(r["peak_rss_bytes"].as_u64().unwrap() > 0);
    }
    assert!(rows[0]["newton_step"]["iterations"].as_u64().unwrap() >= 1);

    // Physics options: six variants, each run finished.
    let variants = v["variants"].as_array().unwrap();
    assert_eq!(variants.len(), 6);
    for r in variants {
        assert_eq!(r["run_status"], "ok", "{r}");
    }

    for f in [
        "work-precision.png",
        "work-precision.csv",
        "scaling.csv",
        "variants.csv",
        "performance.md",
    ] {
        let meta = std::fs::metadata(dir.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(meta.len() > 0, "{f} is empty");
    }
    let md = std::fs::read_to_string(dir.join("performance.md")).unwrap();
    assert!(
        md.contains("**Time step against error** (the same column at 100 cells"),
        "{md}"
    );
    assert!(
        md.contains("without the sweep: steps (rejected)")
            && md.contains("Per doubling of the cells the wall time changed by ×")
            && md.contains("FiPy at the same 100 cells and CFL 0.5 (no Courant number of the table reaches the target error: its most accurate one; run here, one thread)"),
        "{md}"
    );
    let png = std::fs::read(dir.join("work-precision.png")).unwrap();
    assert_eq!(
        &png[..8],
        b"\x89PNG\r\n\x1a\n",
        "work-precision.png is a PNG"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
