//! Two-phase manufactured case: reference values of math-reference §6.2, the sympy cross-check,
//! and derivative consistency of the sources.

use manufactured::laws::carreau::Carreau;
use manufactured::{Dimension, Rheology, TimeLaw, TwoPhase, Upscaling};

#[test]
fn plane_strain_matches_math_reference_6_2() {
    // math-reference §6.2 (sympy, 2D plane strain) at (x, y, t) = (0.3, 0.6, 0.5):
    // f_u = (1.72810, −1.18270), f_V = 0.942168, f_M = 0.901953 (6 significant digits,
    // so tolerance = half a unit of the last digit).
    let case = TwoPhase::spec_6_2(Dimension::PlaneStrain, TimeLaw::Linear);
    let f = case.source([0.3, 0.6, 0.123], 0.5).unwrap();
    assert!((f.f_u[0] - 1.72810).abs() <= 5e-6, "{}", f.f_u[0]);
    assert!((f.f_u[1] + 1.18270).abs() <= 5e-6, "{}", f.f_u[1]);
    assert_eq!(f.f_u[2], 0.0, "plane strain: no z-momentum source");
    assert!(
        (f.f_mixture() - 0.942168).abs() <= 5e-7,
        "{}",
        f.f_mixture()
    );
    assert!((f.f_marrow - 0.901953).abs() <= 5e-7, "{}", f.f_marrow);
}
