//! Whole-run invariances of the lab benchmark (units and a rigid skeleton):
//!
//! - the benchmark posed in SI and in mm–g–s gives the same injection force to 1e-8 relative
//!   (the solver's scaling is built from dimensionally consistent quantities, so the scaled
//!   systems are identical up to round-off);
//! - a rigid skeleton gives the same force as the coupled one to 1e-6 relative (skeleton
//!   displacements of ~1e-10 m change the pore space by ~1e-8 relative).
//!
//! Both use a shortened injection (0.04 ml at 0.4 ml/s) in eight fixed steps of 0.0125 s, so
//! that all runs take the same step sequence and differ only by what is being tested (adaptive
//! steps would add a time-discretization difference of ~1e-4 relative between runs). The
//! runs must not reject a step: a retried step halves dt for the rest of a run without growth
//! (at 0.025 s the rigid run rejected a step and the coupled one did not, so the two
//! integrated different step sequences and their forces differed by 3e-4).

mod common;

fn run_with(overrides: &[&str], tag: &str) -> vertebrox::simulation::outputs::Summary {
    let settings = [
        "injection.volume_m3=4.0e-8",
        "time.dt_initial_s=0.0125",
        "time.dt_max_s=0.0125",
        "time.growth=1.0",
    ];
    common::run_benchmark(&settings, overrides, &format!("invariance-{tag}")).unwrap()
}

#[test]
fn si_and_mm_g_s_give_the_same_force() {
    let si = run_with(&[], "si");
    // Every dimensional input converted to mm, g, s (pressure and viscosity units are 1 Pa and
    // 1 Pa s in this system; permeability mm², rates mm³/s, volumes mm³).
    let mm = run_with(
        &[
            "units=\"mm-g-s\"",
            "mesh.diameter_m=40.0",
            "mesh.height_m=30.0",
            "mesh.cannula_diameter_m=3.0",
            "mesh.tip_depth_m=15.0",
            "skeleton.permeability_m2=2.1e-3",
            "cement.upscaling.r_char_m=0.32",
            "injection.rate_m3_per_s=400.0",
            "injection.volume_m3=40.0",
            "device.plunger_diameter_m=9.0",
            "device.cannula_inner_diameter_m=2.39",
            "device.cannula_length_m=120.0",
        ],
        "mm",
    );
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert_eq!(si.time_steps, mm.time_steps, "same step sequence");
    assert_eq!(
        (si.rejected_steps, mm.rejected_steps),
        (0, 0),
        "fixed steps"
    );
    assert!(
        rel(mm.final_injection_force_n, si.final_injection_force_n) <= 1e-8,
        "{} vs {}",
        mm.final_injection_force_n,
        si.final_injection_force_n
    );
    assert!(rel(mm.final_inlet_pressure_pa, si.final_inlet_pressure_pa) <= 1e-8);
    assert!(rel(mm.injected_volume_m3, si.injected_volume_m3) <= 1e-12);
    assert!(rel(mm.max_displacement_m, si.max_displacement_m) <= 1e-6);
}

#[test]
fn rigid_skeleton_gives_the_same_force() {
    let coupled = run_with(&[], "coupled");
    let rigid = run_with(&["mechanics=rigid"], "rigid");
    let rel = (rigid.final_injection_force_n - coupled.final_injection_force_n).abs()
        / coupled.final_injection_force_n;
    assert!(
        rel <= 1e-6,
        "rigid {} vs coupled {} N (rel {rel:.2e})",
        rigid.final_injection_force_n,
        coupled.final_injection_force_n
    );
    assert_eq!(rigid.max_displacement_m, 0.0);
    assert_eq!(rigid.time_steps, coupled.time_steps, "same step sequence");
    assert_eq!(
        (rigid.rejected_steps, coupled.rejected_steps),
        (0, 0),
        "fixed steps"
    );
    // Displacements of the stiff Al foam stay below the elastic estimate p_max H/(2μ_L + λ_L)
    // (a pore pressure of p_max loading the 30 mm body, μ_L = 28.2 GPa, λ_L = 54.7 GPa).
    let bound = coupled.max_inlet_pressure_pa * 0.030 / (2.0 * 28.2e9 + 54.7e9);
    assert!(
        coupled.max_displacement_m > 0.0 && coupled.max_displacement_m < bound,
        "{} vs bound {bound}",
        coupled.max_displacement_m
    );
    eprintln!(
        "coupled {:.3} s, rigid {:.3} s wall (ratio {:.2})",
        coupled.wall_seconds,
        rigid.wall_seconds,
        coupled.wall_seconds / rigid.wall_seconds
    );
}
