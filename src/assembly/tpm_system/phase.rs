//! The fluids at a vertex and at a flux face, and the saturation steps of Newton updates.
//!
//! Per vertex: each phase's law, relative permeability k_r and its derivative, and the
//! phase's own saturation s^β at the marrow saturation s, evaluated once per vertex and
//! assembly. Per face: the viscosity of the upwind phase from its flux closure and the
//! derivatives of the mobility λ = k_r/μ. Saturation updates toward a degenerate end of the
//! relative permeabilities are taken in ψ = z^m, in which the vanishing mobility is linear.
//! The 1D column system uses the same functions, so that both assemble the same terms.

use crate::assembly::dof_map::DofMap;
use crate::error::Result;
use crate::physics::flux_closure::{ClosureInput, ClosureParams, FluidLaw};
use crate::problem::Phases;

/// Both fluids (0: cement or the single fluid, 1: marrow; with one fluid the second entry
/// repeats the first) at the marrow saturation `s` of a vertex: law, k_r, dk_r/ds, the fluid's
/// own saturation s^β and ds^β/ds. The two relative permeabilities come from one
/// [`BrooksCorey::evaluate`](crate::physics::brooks_corey::BrooksCorey::evaluate).
#[inline]
pub(crate) fn phase_states(phases: &Phases, s: f64) -> [PhaseAtVertex<'_>; 2] {
    match phases {
        Phases::Single { fluid } => {
            let one = PhaseAtVertex {
                law: fluid,
                kr: 1.0,
                dkr: 0.0,
                sb: 1.0,
                dsb: 0.0,
            };
            [one, one]
        }
        Phases::Two {
            cement,
            marrow,
            relative_permeability: bc,
        } => {
            let k = bc.evaluate(s);
            [
                PhaseAtVertex {
                    law: cement,
                    kr: k.cement,
                    dkr: k.d_cement,
                    sb: 1.0 - s,
                    dsb: -1.0,
                },
                PhaseAtVertex {
                    law: marrow,
                    kr: k.marrow,
                    dkr: k.d_marrow,
                    sb: s,
                    dsb: 1.0,
                },
            ]
        }
    }
}

/// A phase's viscosity at a flux face and its derivatives: μ_0 for a Newtonian law, else the
/// law's flux closure at the upwind k_r, the phase fraction n s^β and |∇p| (shared by the
/// hexahedral system and the 1D column system, which must assemble the same terms).
#[derive(Debug, Clone, Copy)]
pub(crate) struct FaceViscosity {
    /// μ \[Pa s\].
    pub(crate) mu: f64,
    d_kr: f64,
    d_phase_fraction: f64,
    d_grad_p: f64,
}

impl FaceViscosity {
    /// The viscosity of `law` at the face (the closure's error unchanged).
    #[inline]
    pub(crate) fn of(
        law: &FluidLaw,
        kr: f64,
        phase_fraction: f64,
        permeability_m2: f64,
        grad_p_pa_per_m: f64,
        params: &ClosureParams,
    ) -> Result<Self> {
        if law.is_newtonian() {
            return Ok(FaceViscosity {
                mu: law.carreau.mu_0_pa_s,
                d_kr: 0.0,
                d_phase_fraction: 0.0,
                d_grad_p: 0.0,
            });
        }
        let input = ClosureInput {
            k_r: kr,
            phase_fraction,
            permeability_m2,
            grad_p_pa_per_m,
        };
        let out = law.closure(&input, params)?;
        Ok(FaceViscosity {
            mu: out.mu_pa_s,
            d_kr: out.d_mu_d_kr,
            d_phase_fraction: out.d_mu_d_phase_fraction,
            d_grad_p: out.d_mu_d_grad_p,
        })
    }

    /// ∂λ/∂|∇p| of the mobility λ = k_r/μ.
    #[inline]
    pub(crate) fn d_lambda_d_grad_p(&self, kr: f64) -> f64 {
        -kr / (self.mu * self.mu) * self.d_grad_p
    }

    /// dλ/ds of λ = k_r/μ through k_r(s) and the phase fraction n s^β(s) (`dkr` = dk_r/ds,
    /// `dsb` = ds^β/ds, `n0` the porosity).
    #[inline]
    pub(crate) fn d_lambda_d_s(&self, kr: f64, dkr: f64, n0: f64, dsb: f64) -> f64 {
        let mu = self.mu;
        (dkr * mu - kr * (self.d_kr * dkr + self.d_phase_fraction * n0 * dsb)) / (mu * mu)
    }
}

/// A saturation step `ds` from the marrow saturation `s` taken toward a degenerate end of the
/// relative permeabilities in ψ = s^m (see `TpmSystem`'s `trial_point`): toward s = 0 with
/// the marrow exponent, toward s = 1 with the cement's m = 3.
#[inline]
pub(crate) fn saturation_step(
    bc: &crate::physics::brooks_corey::BrooksCorey,
    s: f64,
    ds: f64,
) -> f64 {
    const M_CEMENT: f64 = 3.0;
    if ds < 0.0 {
        degenerate_step(s, ds, bc.marrow_exponent())
    } else {
        1.0 - degenerate_step(1.0 - s, -ds, M_CEMENT)
    }
}

/// The step factor that keeps the largest saturation change `max_ds` of a Newton update within
/// `max_change` (1 when it is).
#[inline]
pub(crate) fn saturation_step_limit(max_change: f64, max_ds: f64) -> f64 {
    if max_ds > max_change {
        max_change / max_ds
    } else {
        1.0
    }
}

/// One fluid's state at one vertex's saturation (see [`phase_states`]), computed once per
/// vertex and assembly instead of at each of the up to 36 faces upwinded on it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PhaseAtVertex<'a> {
    pub(crate) law: &'a FluidLaw,
    pub(crate) kr: f64,
    pub(crate) dkr: f64,
    pub(crate) sb: f64,
    pub(crate) dsb: f64,
}

/// Phase `ph`'s balance (0: the first fluid, cement, tested with δp; 1: marrow, tested with
/// δs) at a vertex whose marrow saturation is `s` (unused with one fluid): its row offset in
/// the vertex block, its saturation s^β (1 − s, s, or 1 with one fluid) and ds^β/ds.
#[inline]
pub(super) fn phase_saturation(dofs: &DofMap, ph: usize, s: f64) -> (usize, f64, f64) {
    match (dofs.s, ph) {
        (Some(_), 0) => (dofs.p, 1.0 - s, -1.0),
        (Some(so), _) => (so, s, 1.0),
        (None, _) => (dofs.p, 1.0, 0.0),
    }
}

/// A decrease `dz < 0` of a saturation-like `z ∈ (0, 1]` taken in ψ = z^m:
/// ψ_new = ψ g(t), t = 1 + m dz/z, z_new = z g(t)^(1/m), with g(t) = t for t ≥ τ = 0.1 and the
/// C¹ continuation g(t) = τ²/(2τ − t) below (where the linearised ψ would not stay
/// positive): z_new stays positive, where k_r and its derivative do not vanish, and depends
/// smoothly on the line-search factor that scales `dz`. Increases, and z ≤ 0, are straight.
#[inline]
pub(crate) fn degenerate_step(z: f64, dz: f64, m: f64) -> f64 {
    const TAU: f64 = 0.1;
    if dz >= 0.0 || z <= 0.0 {
        return z + dz;
    }
    let t = 1.0 + m * dz / z;
    let g = if t >= TAU {
        t
    } else {
        TAU * TAU / (2.0 * TAU - t)
    };
    // g^(1/m): closed forms for the cement end (m = 3) and the marrow end at λ_bc = 2
    // (m = b = 4, the Buckley–Leverett cases), correctly rounded or within an ulp of powf
    // (whose exponent 1/m is itself rounded); powf took 8 % of the 1D Buckley–Leverett
    // column's run time.
    let root = if m == 3.0 {
        g.cbrt()
    } else if m == 4.0 {
        g.sqrt().sqrt()
    } else {
        g.powf(1.0 / m)
    };
    z * root
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::SplitMix64;

    /// The saturation step in ψ = z^m: the closed-form roots (m = 3, 4) equal powf's to
    /// round-off (both within an ulp or two of g^(1/m); powf's exponent 1/m is itself
    /// rounded, 2e-16 relative), every m keeps z positive, the step agrees with the straight
    /// one to first order, and increases are straight. First order: z_new = z (1 + m δ)^(1/m)
    /// with δ = dz/z, whose second δ-derivative is −(m − 1)(1 + m δ)^(1/m − 2), at most
    /// 4 (m − 1) in size for m |δ| ≤ 1/2; so |z_new − (z + dz)| ≤ 2 (m − 1) dz²/z there.
    #[test]
    fn degenerate_step_roots_and_first_order() {
        let mut rng = SplitMix64::new(23);
        for m in [3.0, 4.0, 11.0 / 3.0, 5.0] {
            for _ in 0..2000 {
                let z = 0.5 * (rng.next_symmetric() + 1.0) + 1e-6;
                let dz = -z * 1.5 * 0.5 * (rng.next_symmetric() + 1.0);
                let new = degenerate_step(z, dz, m);
                let t = 1.0 + m * dz / z;
                let g = if t >= 0.1 { t } else { 0.01 / (0.2 - t) };
                let reference = z * g.powf(1.0 / m);
                assert!(
                    (new - reference).abs() <= 1e-15 * reference,
                    "m {m}, z {z}, dz {dz}: {new} vs {reference}"
                );
                assert!(new > 0.0, "m {m}, z {z}, dz {dz}");
                if m * dz.abs() / z <= 0.5 {
                    let second = 2.0 * (m - 1.0) * dz * dz / z;
                    assert!(
                        (new - (z + dz)).abs() <= second + 1e-15,
                        "m {m}, z {z}, dz {dz}"
                    );
                }
                assert_eq!(degenerate_step(z, -dz, m), z - dz, "increase");
            }
        }
    }
}
