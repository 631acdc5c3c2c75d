//! `vertebrox paper --quick`: the coarse 1D-column reproduction must show the findings of the
//! source paper that follow from the physics (docs/model.md §7), whatever the mesh.

use vertebrox_studies::paper::{run_paper, PaperOptions};

#[test]
fn quick_reproduction_shows_the_physical_findings() {
    let out = std::env::temp_dir().join(format!("vertebrox-paper-quick-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = run_paper(&PaperOptions {
        out_dir: out.clone(),
        quick: true,
        reuse: false,
        analyse_only: false,
        verbose: false,
    })
    .expect("quick reproduction runs");
    let f = &o.findings;
    let bench = |m: &str, r: &str| f.bench(m, r).unwrap_or_else(|| panic!("run bench-{r}-{m}"));

    // Shear thinning: a Newtonian cement would need exactly 4× the force (pressures linear in
    // Q, both device and porous part); with n_rh = 0.3 the power-law range scales as 4^0.3 ≈ 1.5.
    for m in ["cannella", "hirasaki-pope"] {
        let ratio = bench(m, "q04").end_force_n / bench(m, "q01").end_force_n;
        assert!(ratio > 1.0 && ratio < 2.0, "{m}: F(0.4)/F(0.1) = {ratio}");
    }
    // Hirasaki–Pope's C = 0.69 < 6.0 (Cannella) means a lower effective shear rate, hence a
    // higher viscosity and a higher porous pressure at both rates (the device part is shared).
    for r in ["q01", "q04"] {
        let (h, c) = (bench("hirasaki-pope", r), bench("cannella", r));
        assert!(
            h.mean_force_n > c.mean_force_n,
            "{r}: HP {} N vs Cannella {} N",
            h.mean_force_n,
            c.mean_force_n
        );
        assert!(h.end_inlet_pressure_pa > c.end_inlet_pressure_pa);
    }
    // Air-filled foam: the cement-filled length grows with time and air offers no resistance,
    // so the force rises (F(0.9 t_end) > F(0.1 t_end)) in every run.
    for m in &f.benchmark {
        assert!(
            m.rise_ratio > 1.0,
            "{}: F(0.9)/F(0.1) = {}",
            m.id,
            m.rise_ratio
        );
    }
    // Marrow 1e3 Pa s, far more viscous than the sheared cement (tens of Pa s): the resistance
    // of the marrow-filled column falls as cement (partially) replaces it; unstable
    // displacement leaves a diffuse cloud that reaches farther.
    let visc = f.marrow_case("newtonian", 1e3).expect("marrow 1e3 run");
    let thin = f.marrow_case("newtonian", 1e-2).expect("marrow 1e-2 run");
    assert!(
        visc.peak_time_rel < 0.5,
        "peak at {} t_end",
        visc.peak_time_rel
    );
    assert!(visc.end_force_n < 0.9 * visc.max_force_n);
    let (cv, ct) = (visc.cloud.unwrap(), thin.cloud.unwrap());
    assert!(
        cv.filling_ratio < 0.5,
        "viscous marrow filling ratio {}",
        cv.filling_ratio
    );
    assert!(cv.reach_m > ct.reach_m);
    // Marrow 1e-2 Pa s, less viscous than the cement: stable, compact, saturated cloud and a
    // force that keeps rising (end force within 2 % of the maximum).
    assert!(thin.end_force_n >= 0.98 * thin.max_force_n);
    assert!(
        ct.filling_ratio > 0.8,
        "thin marrow filling ratio {}",
        ct.filling_ratio
    );
    // Skeleton displacement of the coupled run: the source reports ~1e-10 m (foam); any value
    // above 1e-8 m would mean the coupling is mis-scaled.
    assert!(!f.max_displacement_m.is_empty());
    for (id, u) in &f.max_displacement_m {
        assert!(*u < 1e-8 && u.is_finite(), "{id}: {u} m");
    }
    // The rheology fit recovers the published λ_rh and n_rh from pressures it did not produce
    // (closed-form tube flow; the fit's tolerance is 1e-13 on log residuals).
    assert!((f.rheology.lambda_s / 1.38 - 1.0).abs() < 1e-6);
    assert!((f.rheology.n / 0.30 - 1.0).abs() < 1e-6);
    // Outputs: figures with their data, report, manuscript.
    for name in [
        "bench_force_q04",
        "bench_force_q01",
        "marrow_force",
        "rheology_fit",
        "device_sensitivity",
    ] {
        let png = out.join("figures").join(format!("{name}.png"));
        let len = std::fs::metadata(&png).map(|m| m.len()).unwrap_or(0);
        assert!(len > 10_000, "{} has {len} bytes", png.display());
        assert!(out.join("figures").join(format!("{name}.csv")).exists());
    }
    let report = std::fs::read_to_string(out.join("REPORT.md")).unwrap();
    assert!(report.contains("agrees"));
    assert!(out.join("paper.md").exists());
    let _ = std::fs::remove_dir_all(&out);
}
