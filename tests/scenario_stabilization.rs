//! The equal-order pressure stabilisation as a scenario key (`[discretization]
//! pressure_stabilization`): it parses, acts on a coupled run while the volume balance still
//! closes (its fluxes are counted), does nothing for a rigid skeleton (the term needs the
//! deformation coupling), and a bad factor is an error naming the key.

mod common;

fn short_run(
    overrides: &[&str],
    tag: &str,
) -> vertebrox::Result<vertebrox::simulation::outputs::Summary> {
    common::run_benchmark(common::SHORT_RUN, overrides, &format!("stab-{tag}"))
}

const ON: &str =
    "discretization.pressure_stabilization={ method = \"fluid-pressure-laplacian\", factor = 1.0 }";

#[test]
fn stabilisation_key_acts_on_coupled_runs_and_keeps_the_balance() {
    let plain = short_run(&[], "plain").unwrap();
    let stab = short_run(&[ON], "on").unwrap();
    assert_eq!(stab.status, "ok");
    assert!(
        stab.volume_balance_rel_error <= 1e-10,
        "{}",
        stab.volume_balance_rel_error
    );
    // The term is active: the inlet pressure changes (not bitwise equal to the plain run).
    assert_ne!(stab.final_inlet_pressure_pa, plain.final_inlet_pressure_pa);
    // Rigid skeleton: no deformation coupling, the option adds nothing (bitwise equal).
    let rigid = short_run(&["mechanics=rigid"], "rigid").unwrap();
    let rigid_on = short_run(&["mechanics=rigid", ON], "rigid-on").unwrap();
    assert_eq!(
        rigid.final_inlet_pressure_pa,
        rigid_on.final_inlet_pressure_pa
    );
}

#[test]
fn bad_factor_and_unknown_method_are_errors_naming_the_key() {
    let e = short_run(
        &["discretization.pressure_stabilization={ method = \"fluid-pressure-laplacian\", factor = -1.0 }"],
        "bad",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("discretization.pressure_stabilization.factor"),
        "{e}"
    );
    let e = short_run(
        &["discretization.pressure_stabilization={ method = \"brezzi\" }"],
        "unknown",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("brezzi") || e.contains("pressure_stabilization"),
        "{e}"
    );
}
