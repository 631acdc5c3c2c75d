//! Sources computed here by automatic differentiation vs. the independent symbolic derivation
//! of `scripts/sympy_sources.py` (values committed in `tests/data/sympy_sources.txt`).

use manufactured::{Biot, Dimension, Elasticity, Rheology, TimeLaw, TwoPhase};

fn time_law(name: &str) -> TimeLaw {
    match name {
        "linear" => TimeLaw::Linear,
        "saturating" => TimeLaw::Saturating {
            time_constant_s: 1.0,
        },
        _ => TimeLaw::Linear, // "none": elasticity is time independent
    }
}

#[test]
fn sources_match_sympy() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/sympy_sources.txt");
    let text = std::fs::read_to_string(path).expect("committed sympy data");
    let mut checked = 0;
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.is_empty())
    {
        let w: Vec<&str> = line.split_whitespace().collect();
        let v: Vec<f64> = w[2..].iter().map(|s| s.parse().unwrap()).collect();
        let (x, t) = ([v[0], v[1], v[2]], v[3]);
        let (fu_ref, f1_ref, f2_ref) = ([v[4], v[5], v[6]], v[7], v[8]);
        let law = time_law(w[1]);
        // Parameters as in the script: μ_L = 2, λ_L = 3, K = 1/2, μ_f = 3/2, n^F_0 = 4/5,
        // λ_bc = 2, μ_C = 10, μ_M = 1.
        let (fu, f1, f2) = match w[0] {
            "elasticity" => {
                let e = Elasticity::reference(2.0, 3.0);
                (e.source(x, t).f_u, 0.0, 0.0)
            }
            "biot" => {
                let b = Biot {
                    mu_l_pa: 2.0,
                    lambda_l_pa: 3.0,
                    permeability_m2: 0.5,
                    mu_fluid_pa_s: 1.5,
                    ..Biot::unit(Dimension::Three, law)
                };
                let f = b.source(x, t);
                (f.f_u, f.f_p, 0.0)
            }
            "two_phase" => {
                let c = TwoPhase {
                    mu_l_pa: 2.0,
                    lambda_l_pa: 3.0,
                    permeability_m2: 0.5,
                    porosity: 0.8,
                    lambda_bc: 2.0,
                    cement: Rheology::Newtonian { mu_pa_s: 10.0 },
                    marrow: Rheology::Newtonian { mu_pa_s: 1.0 },
                    ..TwoPhase::spec_6_2(Dimension::Three, law)
                };
                let f = c.source(x, t).unwrap();
                (f.f_u, f.f_cement, f.f_marrow)
            }
            other => panic!("unknown case {other}"),
        };
        // Two exact evaluations of the same expression: agreement to round-off (1e-12 relative
        // to the largest term, which is O(1..30) here).
        for (a, b) in fu
            .iter()
            .chain([f1, f2].iter())
            .zip(fu_ref.iter().chain([f1_ref, f2_ref].iter()))
        {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "{line}: {a} vs {b}"
            );
        }
        checked += 1;
    }
    // 1 elasticity + 2 time laws × 2 cases, at 3 points each.
    assert_eq!(checked, 15);
}
