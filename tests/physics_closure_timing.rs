//! Rough per-call timings of the flux closure (a measurement, not a pass/fail check beyond the
//! results being solutions): run in release with
//! `cargo test --release --test physics_closure_timing -- --ignored --nocapture`.
//! The criterion benches (benches/physics_closures.rs) are the careful measurement.

use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;
use vertebrox::physics::capillary_bundle::CapillaryBundle;
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::flux_closure::{ClosureInput, ClosureParams, FluidLaw};

#[test]
#[ignore = "timing measurement; run in release with --ignored --nocapture"]
fn closure_time_per_call() {
    let cement = Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap();
    let params = ClosureParams::default();
    let laws = [
        ("newtonian", FluidLaw::newtonian(0.004).unwrap()),
        (
            "cannella",
            FluidLaw::new(cement, Some(Arc::new(CapillaryBundle::cannella()))).unwrap(),
        ),
        (
            "hirasaki-pope",
            FluidLaw::new(cement, Some(Arc::new(CapillaryBundle::hirasaki_pope()))).unwrap(),
        ),
    ];
    let calls = 200_000;
    for (name, law) in &laws {
        // Gradients spread over 1e2..1e10 Pa/m (plateau to power-law range), fixed sequence.
        let inputs: Vec<ClosureInput> = (0..1000)
            .map(|i| ClosureInput {
                k_r: 0.05 + 0.9 * ((i * 7919) % 1000) as f64 / 1000.0,
                phase_fraction: 0.1 + 0.8 * ((i * 104729) % 1000) as f64 / 1000.0,
                permeability_m2: 2.1e-9,
                grad_p_pa_per_m: 10f64.powf(2.0 + 8.0 * i as f64 / 1000.0),
            })
            .collect();
        let mut iters = 0u64;
        let mut max_iters = 0u32;
        let t = Instant::now();
        for k in 0..calls {
            let inp = &inputs[k % inputs.len()];
            let o = law.closure(black_box(inp), &params).unwrap();
            iters += o.iterations as u64;
            max_iters = max_iters.max(o.iterations);
            // Each result solves its equation (stopping test 1e-13 relative).
            let target = inp.k_r * inp.permeability_m2 * inp.grad_p_pa_per_m;
            assert!((o.darcy_flux_m_per_s * o.mu_pa_s - target).abs() <= 1e-12 * target);
        }
        let ns = t.elapsed().as_nanos() as f64 / calls as f64;
        eprintln!(
            "closure/{name}: {ns:.0} ns/call (incl. residual check), mean {:.2} iterations, max {max_iters}",
            iters as f64 / calls as f64
        );
    }
}
