//! Linear isotropic elasticity of the solid skeleton (Hooke's law, small strain), docs/model.md §2:
//!
//! $$\sigma_E = 2\mu_L\,\varepsilon + \lambda_L\,\mathrm{tr}(\varepsilon)\,I,\qquad
//! C_{ijkl} = \lambda_L\,\delta_{ij}\delta_{kl} + \mu_L(\delta_{ik}\delta_{jl} + \delta_{il}\delta_{jk}).$$
//!
//! Two parametrisations linked by `From`: Lamé ([`LameParameters`], μ_L and λ_L in Pa) and
//! engineering ([`YoungPoisson`], E in Pa and ν):
//!
//! μ = E / (2(1+ν)),  λ = E ν / ((1+ν)(1−2ν));   E = μ(3λ+2μ)/(λ+μ),  ν = λ / (2(λ+μ)).
//!
//! Admissible (positive-definite) range: E > 0 and −1 < ν < 1/2, equivalently μ > 0 and
//! bulk modulus κ = λ + 2μ/3 > 0.
//!
//! Voigt convention used by [`LameParameters::tangent_voigt`]: order (xx, yy, zz, yz, xz, xy),
//! stress components as they are, strain shear components as *engineering* shears
//! γ_ij = 2 ε_ij, so that σ_V = C_V ε_V and the energy is ½ ε_V·C_V ε_V.

use crate::error::{Error, Result};

/// Voigt index pairs in the order (xx, yy, zz, yz, xz, xy).
pub const VOIGT_PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)];

/// Lamé parameters of the skeleton. Construct with [`LameParameters::new`] (validated) or from
/// a validated [`YoungPoisson`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LameParameters {
    /// Shear modulus μ_L \[Pa\], > 0.
    pub mu_pa: f64,
    /// First Lamé parameter λ_L \[Pa\], > −2μ_L/3 (positive bulk modulus).
    pub lambda_pa: f64,
}

/// Young's modulus and Poisson ratio. Construct with [`YoungPoisson::new`] (validated).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct YoungPoisson {
    /// Young's modulus E \[Pa\], > 0.
    pub young_modulus_pa: f64,
    /// Poisson ratio ν \[-\], in (−1, 1/2).
    pub poisson_ratio: f64,
}

impl YoungPoisson {
    /// Validated constructor: E finite and > 0, ν in the open interval (−1, 0.5).
    pub fn new(young_modulus_pa: f64, poisson_ratio: f64) -> Result<Self> {
        if !(young_modulus_pa.is_finite() && young_modulus_pa > 0.0) {
            return Err(Error::invalid(
                "young-modulus",
                young_modulus_pa,
                "a finite modulus > 0 Pa",
            ));
        }
        if !(poisson_ratio.is_finite() && poisson_ratio > -1.0 && poisson_ratio < 0.5) {
            return Err(Error::invalid(
                "poisson-ratio",
                poisson_ratio,
                "a ratio in (-1, 0.5)",
            ));
        }
        Ok(YoungPoisson {
            young_modulus_pa,
            poisson_ratio,
        })
    }
}

impl LameParameters {
    /// Validated constructor: μ finite and > 0, λ finite and > −2μ/3.
    pub fn new(mu_pa: f64, lambda_pa: f64) -> Result<Self> {
        if !(mu_pa.is_finite() && mu_pa > 0.0) {
            return Err(Error::invalid("lame-mu", mu_pa, "a finite modulus > 0 Pa"));
        }
        if !(lambda_pa.is_finite() && lambda_pa > -2.0 * mu_pa / 3.0) {
            return Err(Error::invalid(
                "lame-lambda",
                lambda_pa,
                format!(
                    "a finite value > -2 mu / 3 = {} Pa (positive bulk modulus)",
                    -2.0 * mu_pa / 3.0
                ),
            ));
        }
        Ok(LameParameters { mu_pa, lambda_pa })
    }

    /// Effective stress σ_E = 2μ ε + λ tr(ε) I \[Pa\] for a (symmetric) small-strain tensor ε.
    #[inline]
    pub fn stress(&self, strain: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let tr = strain[0][0] + strain[1][1] + strain[2][2];
        let mut s = [[0.0; 3]; 3];
        for (i, row) in s.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = 2.0 * self.mu_pa * strain[i][j];
            }
            row[i] += self.lambda_pa * tr;
        }
        s
    }

    /// Component C_ijkl = λ δ_ij δ_kl + μ (δ_ik δ_jl + δ_il δ_jk) \[Pa\] of the (constant) tangent
    /// ∂σ_ij/∂ε_kl (with ε treated as symmetric). Indices in 0..3.
    #[inline]
    pub fn tangent_component(&self, i: usize, j: usize, k: usize, l: usize) -> f64 {
        let d = |a: usize, b: usize| if a == b { 1.0 } else { 0.0 };
        self.lambda_pa * d(i, j) * d(k, l) + self.mu_pa * (d(i, k) * d(j, l) + d(i, l) * d(j, k))
    }

    /// Contraction C : δε \[Pa\] of the tangent with a strain increment. Hooke's law is linear,
    /// so this equals [`stress`](Self::stress) of the increment; it is spelled out for callers
    /// that think in terms of the tangent.
    #[inline]
    pub fn tangent_contract(&self, d_strain: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        self.stress(d_strain)
    }

    /// The 6×6 Voigt tangent \[Pa\] in the order (xx, yy, zz, yz, xz, xy) with engineering shear
    /// strains: diagonal blocks λ + 2μ (normal) and μ (shear), off-diagonal normal λ.
    pub fn tangent_voigt(&self) -> [[f64; 6]; 6] {
        let mut c = [[0.0; 6]; 6];
        for (a, &(i, j)) in VOIGT_PAIRS.iter().enumerate() {
            for (b, &(k, l)) in VOIGT_PAIRS.iter().enumerate() {
                c[a][b] = self.tangent_component(i, j, k, l);
            }
        }
        c
    }

    /// Bulk modulus κ = λ + 2μ/3 \[Pa\].
    pub fn bulk_modulus_pa(&self) -> f64 {
        self.lambda_pa + 2.0 * self.mu_pa / 3.0
    }
}

impl From<YoungPoisson> for LameParameters {
    fn from(yp: YoungPoisson) -> Self {
        let (e, nu) = (yp.young_modulus_pa, yp.poisson_ratio);
        LameParameters {
            mu_pa: e / (2.0 * (1.0 + nu)),
            lambda_pa: e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
        }
    }
}

impl From<LameParameters> for YoungPoisson {
    fn from(l: LameParameters) -> Self {
        let (mu, la) = (l.mu_pa, l.lambda_pa);
        YoungPoisson {
            young_modulus_pa: mu * (3.0 * la + 2.0 * mu) / (la + mu),
            poisson_ratio: la / (2.0 * (la + mu)),
        }
    }
}

/// Strain tensor → Voigt vector (xx, yy, zz, 2yz, 2xz, 2xy) with engineering shears.
pub fn strain_to_voigt(e: &[[f64; 3]; 3]) -> [f64; 6] {
    [
        e[0][0],
        e[1][1],
        e[2][2],
        e[1][2] + e[2][1],
        e[0][2] + e[2][0],
        e[0][1] + e[1][0],
    ]
}

/// Stress tensor → Voigt vector (xx, yy, zz, yz, xz, xy).
pub fn stress_to_voigt(s: &[[f64; 3]; 3]) -> [f64; 6] {
    [s[0][0], s[1][1], s[2][2], s[1][2], s[0][2], s[0][1]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn sym(a: [f64; 6]) -> [[f64; 3]; 3] {
        [[a[0], a[5], a[4]], [a[5], a[1], a[3]], [a[4], a[3], a[2]]]
    }

    #[test]
    fn aluminium_textbook_values() {
        // E = 70 GPa, ν = 1/3: μ = E/(2·4/3) = 26.25 GPa, λ = E(1/3)/((4/3)(1/3)) = 52.5 GPa.
        let l: LameParameters = YoungPoisson::new(70e9, 1.0 / 3.0).unwrap().into();
        assert!((l.mu_pa - 26.25e9).abs() <= 1e-6);
        assert!((l.lambda_pa - 52.5e9).abs() <= 1e-4);
    }

    #[test]
    fn rejects_out_of_range_by_name() {
        let e = YoungPoisson::new(1e9, 0.5).unwrap_err().to_string();
        assert!(e.contains("poisson-ratio") && e.contains("0.5"), "{e}");
        let e = YoungPoisson::new(0.0, 0.3).unwrap_err().to_string();
        assert!(e.contains("young-modulus"), "{e}");
        let e = LameParameters::new(3.0, -2.0).unwrap_err().to_string();
        assert!(e.contains("lame-lambda") && e.contains("-2"), "{e}");
        assert!(LameParameters::new(-1.0, 0.0).is_err());
        assert!(LameParameters::new(f64::NAN, 0.0).is_err());
        // Boundary of admissibility on the Lamé side maps into the open ν interval.
        assert!(LameParameters::new(3.0, -1.99).is_ok());
    }

    #[test]
    fn voigt_tangent_is_symmetric_with_expected_blocks() {
        let l = LameParameters::new(2.0, 5.0).unwrap();
        let c = l.tangent_voigt();
        for (a, row) in c.iter().enumerate() {
            for (b, v) in row.iter().enumerate() {
                assert_eq!(*v, c[b][a]);
                // Exact small integers: λ+2μ = 9, λ = 5, μ = 2, zero elsewhere.
                let expect = match (a < 3, b < 3, a == b) {
                    (true, true, true) => 9.0,
                    (true, true, false) => 5.0,
                    (false, false, true) => 2.0,
                    _ => 0.0,
                };
                assert_eq!(*v, expect, "C[{a}][{b}]");
            }
        }
    }

    proptest! {
        #[test]
        fn young_poisson_round_trip(e in 1e3f64..1e12, nu in -0.99f64..0.499) {
            let yp = YoungPoisson::new(e, nu).unwrap();
            let l = LameParameters::from(yp);
            // The Lamé pair of an admissible (E, ν) is admissible.
            prop_assert!(LameParameters::new(l.mu_pa, l.lambda_pa).is_ok());
            let back = YoungPoisson::from(l);
            // Conversions are a few flops each; 1−2ν ≥ 0.002 loses at most ~3 digits.
            prop_assert!((back.young_modulus_pa - e).abs() <= 1e-11 * e);
            prop_assert!((back.poisson_ratio - nu).abs() <= 1e-11);
        }

        #[test]
        fn stress_equals_voigt_tangent_times_strain(
            v in proptest::array::uniform6(-1e-2f64..1e-2),
            mu in 1e6f64..1e10, ratio in -0.66f64..10.0,
        ) {
            let l = LameParameters::new(mu, ratio * mu).unwrap();
            let eps = sym(v);
            let s = l.stress(&eps);
            // σ is symmetric for symmetric ε.
            for (i, row) in s.iter().enumerate() { for (j, v) in row.iter().enumerate() { prop_assert_eq!(*v, s[j][i]); } }
            let ev = strain_to_voigt(&eps);
            let sv = stress_to_voigt(&s);
            let c = l.tangent_voigt();
            let scale = mu * (1.0 + ratio.abs()) * 1e-2;
            for a in 0..6 {
                let cs: f64 = (0..6).map(|b| c[a][b] * ev[b]).sum();
                // Same arithmetic up to summation order: a few ulps of the stress scale.
                prop_assert!((cs - sv[a]).abs() <= 1e-13 * scale, "a={} {} vs {}", a, cs, sv[a]);
            }
            // Major symmetry in index form: C_ijkl = C_klij = C_jikl.
            for (i, j, k, ll) in [(0, 1, 0, 1), (0, 0, 1, 1), (1, 2, 2, 1), (0, 2, 1, 1)] {
                prop_assert_eq!(l.tangent_component(i, j, k, ll), l.tangent_component(k, ll, i, j));
                prop_assert_eq!(l.tangent_component(i, j, k, ll), l.tangent_component(j, i, k, ll));
            }
        }

        #[test]
        fn tangent_matches_central_differences(
            v in proptest::array::uniform6(-1e-2f64..1e-2),
            mu in 1e6f64..1e10, ratio in -0.66f64..10.0,
        ) {
            let l = LameParameters::new(mu, ratio * mu).unwrap();
            let eps = sym(v);
            let h = 1e-7;
            let scale = mu * (1.0 + ratio.abs());
            for k in 0..3 {
                for ll in 0..3 {
                    // Symmetric perturbation of ε_kl and ε_lk (each by h/2 off-diagonal so the
                    // derivative is with respect to the symmetric component, as in C_ijkl).
                    let mut ep = eps;
                    let mut em = eps;
                    if k == ll {
                        ep[k][k] += h;
                        em[k][k] -= h;
                    } else {
                        ep[k][ll] += 0.5 * h; ep[ll][k] += 0.5 * h;
                        em[k][ll] -= 0.5 * h; em[ll][k] -= 0.5 * h;
                    }
                    let (sp, sm) = (l.stress(&ep), l.stress(&em));
                    for i in 0..3 {
                        for j in 0..3 {
                            let fd = (sp[i][j] - sm[i][j]) / (2.0 * h);
                            // Linear law: central differences exact up to cancellation,
                            // ~ulp(σ)/h ≈ 1e-16·1e-2/1e-7 = 1e-11 relative to the modulus.
                            let c = if k == ll {
                                l.tangent_component(i, j, k, ll)
                            } else {
                                0.5 * (l.tangent_component(i, j, k, ll) + l.tangent_component(i, j, ll, k))
                            };
                            prop_assert!((fd - c).abs() <= 1e-8 * scale, "{} {} {} {}: {} vs {}", i, j, k, ll, fd, c);
                        }
                    }
                }
            }
        }
    }
}
