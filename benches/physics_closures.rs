//! Criterion benchmarks of the pointwise closures the coupled solver calls at every flux face
//! in every Newton iteration: the capillary-bundle viscosity evaluation and the implicit flux
//! closure, per model and regime (Carreau plateau, transition, power-law range), plus the
//! Newtonian path and the tabulated average-viscosity model of the default scenario (from the
//! Newtonian start, as the assembly calls it, and from a guess 0.1 % off the root, as a caller
//! holding the previous iterate's flux would; on the plateau, |∇p| = 1e3 Pa/m, the root lies
//! below the table's range and the exact model runs). Set-up stays outside the timed closures.
//!
//! Needs `[[bench]] name = "physics_closures" harness = false` in Cargo.toml; run with
//! `cargo bench --bench physics_closures`.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::sync::Arc;
use vertebrox::physics::average_viscosity::{AverageViscosity, AverageViscosityTable, Variant};
use vertebrox::physics::brooks_corey::BrooksCorey;
use vertebrox::physics::capillary_bundle::CapillaryBundle;
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::flux_closure::{ClosureInput, ClosureParams, FluidLaw};
use vertebrox::physics::upscaling::{PoreState, Upscaling};

fn cement() -> Carreau {
    // Paper's cement (docs/model.md §6).
    Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap()
}

fn bench_effective_viscosity(c: &mut Criterion) {
    let f = cement();
    for (name, m) in [
        ("cannella", CapillaryBundle::cannella()),
        ("hirasaki-pope", CapillaryBundle::hirasaki_pope()),
    ] {
        let s = PoreState {
            seepage_velocity_m_per_s: 3e-2,
            phase_fraction: 0.92,
            k_r: 1.0,
            permeability_m2: 2.1e-9,
            grad_p_pa_per_m: 0.0,
        };
        c.bench_function(&format!("effective_viscosity/{name}"), |b| {
            b.iter(|| m.effective_viscosity(black_box(&f), black_box(&s)))
        });
    }
}

fn bench_closure(c: &mut Criterion) {
    let params = ClosureParams::default();
    let newtonian = FluidLaw::newtonian(0.004).unwrap();
    let inp = |g: f64| ClosureInput {
        k_r: 0.6,
        phase_fraction: 0.5,
        permeability_m2: 2.1e-9,
        grad_p_pa_per_m: g,
    };
    c.bench_function("closure/newtonian", |b| {
        b.iter(|| newtonian.closure(black_box(&inp(1e6)), &params))
    });
    for (name, m) in [
        ("cannella", CapillaryBundle::cannella()),
        ("hirasaki-pope", CapillaryBundle::hirasaki_pope()),
    ] {
        let law = FluidLaw::new(cement(), Some(Arc::new(m))).unwrap();
        // |∇p| = 1e3 (plateau), 1e6 (transition), 1e9 (power-law range) Pa/m.
        for (regime, g) in [("plateau", 1e3), ("transition", 1e6), ("power-law", 1e9)] {
            c.bench_function(&format!("closure/{name}/{regime}"), |b| {
                b.iter(|| law.closure(black_box(&inp(g)), &params))
            });
        }
    }
    // The default scenario's cement model: average viscosity, variant A, r_char = 0.32 mm,
    // tabulated for the cement (scenarios/foam-benchmark.toml).
    let table = AverageViscosityTable::new(
        AverageViscosity::new(0.32e-3, Variant::A).unwrap(),
        &cement(),
    )
    .unwrap();
    let law = FluidLaw::new(cement(), Some(Arc::new(table))).unwrap();
    for (regime, g) in [("plateau", 1e3), ("transition", 1e6), ("power-law", 1e9)] {
        let root = law.closure(&inp(g), &params).unwrap().darcy_flux_m_per_s;
        c.bench_function(&format!("closure/average-viscosity-table/{regime}"), |b| {
            b.iter(|| law.closure(black_box(&inp(g)), &params))
        });
        c.bench_function(
            &format!("closure/average-viscosity-table/{regime}/guess"),
            |b| {
                b.iter(|| {
                    law.closure_with_guess(black_box(&inp(g)), &params, black_box(root * 1.001))
                })
            },
        );
    }
}

fn bench_brooks_corey(c: &mut Criterion) {
    let bc = BrooksCorey::new(2.0).unwrap();
    c.bench_function("brooks_corey/kr_and_derivatives", |b| {
        b.iter(|| {
            let s = black_box(0.37);
            bc.kr_cement(s) + bc.d_kr_cement(s) + bc.kr_marrow(s) + bc.d_kr_marrow(s)
        })
    });
}

criterion_group!(
    benches,
    bench_effective_viscosity,
    bench_closure,
    bench_brooks_corey
);
criterion_main!(benches);
