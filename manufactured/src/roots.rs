//! Scalar root finding: a bracketed safeguarded Newton (`f64`), Brent's method (`f64`), and the
//! dual-number polish that turns a converged `f64` root into a root carrying exact derivatives.

use crate::dual::Dual;
use crate::error::{Error, Result};
use crate::scalar::Scalar;

/// Relative tolerance on the root of the bracketed Newton / Brent solves.
pub const ROOT_TOL: f64 = 1e-15;

/// Maximum number of iterations of every scalar solve here.
pub const MAX_ITER: usize = 200;

/// Finds `y` with `r(y) = 0` for an increasing `r`, starting from `y0`.
///
/// `r` returns `(value, slope)`. First brackets the root by stepping `y0 ± step·2^k`, then runs
/// Newton safeguarded by bisection (the Newton step is taken only if it stays in the bracket).
pub fn solve_increasing(
    context: &str,
    mut r: impl FnMut(f64) -> (f64, f64),
    y0: f64,
    step: f64,
) -> Result<f64> {
    let (r0, _) = r(y0);
    if r0 == 0.0 {
        return Ok(y0);
    }
    // Bracket.
    let (mut lo, mut hi) = (y0, y0);
    let mut h = step;
    let mut found = false;
    for _ in 0..80 {
        if r0 < 0.0 {
            lo = hi;
            hi = y0 + h;
            if r(hi).0 >= 0.0 {
                found = true;
                break;
            }
        } else {
            hi = lo;
            lo = y0 - h;
            if r(lo).0 <= 0.0 {
                found = true;
                break;
            }
        }
        h *= 2.0;
    }
    if !found {
        return Err(Error::numerical(
            context,
            format!("no sign change found around y0 = {y0} (last bracket [{lo}, {hi}])"),
        ));
    }
    let mut y = 0.5 * (lo + hi);
    for _ in 0..MAX_ITER {
        let (v, dv) = r(y);
        if !v.is_finite() {
            return Err(Error::numerical(
                context,
                format!("residual not finite at y = {y}"),
            ));
        }
        if v == 0.0 {
            return Ok(y);
        }
        if v < 0.0 {
            lo = y;
        } else {
            hi = y;
        }
        let newton = y - v / dv;
        let y_new = if dv > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (y_new - y).abs() <= ROOT_TOL * (1.0 + y.abs()) || hi - lo <= ROOT_TOL * (1.0 + y.abs())
        {
            return Ok(y_new);
        }
        y = y_new;
    }
    Err(Error::numerical(
        context,
        format!("no convergence in {MAX_ITER} iterations, bracket [{lo}, {hi}]"),
    ))
}

/// Brent's method for `f(x) = 0` on `[a, b]` with `f(a) f(b) ≤ 0` (Brent 1973, `zero`).
pub fn brent(context: &str, f: impl Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> Result<f64> {
    let (mut a, mut b) = (a, b);
    let (mut fa, mut fb) = (f(a), f(b));
    if fa == 0.0 {
        return Ok(a);
    }
    if fb == 0.0 {
        return Ok(b);
    }
    if fa * fb > 0.0 || !fa.is_finite() || !fb.is_finite() {
        return Err(Error::numerical(
            context,
            format!("no sign change on [{a}, {b}]: f = {fa}, {fb}"),
        ));
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..MAX_ITER {
        if fb * fc > 0.0 {
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let xm = 0.5 * (c - b);
        if xm.abs() <= tol1 || fb == 0.0 {
            return Ok(b);
        }
        if e.abs() >= tol1 && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * xm * s;
                q = 1.0 - s;
            } else {
                let qq = fa / fc;
                let r = fb / fc;
                p = s * (2.0 * xm * qq * (qq - r) - (b - a) * (r - 1.0));
                q = (qq - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            if 2.0 * p < (3.0 * xm * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = xm;
                e = d;
            }
        } else {
            d = xm;
            e = d;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol1 { d } else { tol1.copysign(xm) };
        fb = f(b);
    }
    Err(Error::numerical(
        context,
        format!("Brent: no convergence in {MAX_ITER} iterations near {b}"),
    ))
}

/// Lifts a converged `f64` root `z0` of `r(z; θ) = 0` to `T`, so that it carries the exact
/// derivatives of the root with respect to whatever `θ` depends on.
///
/// `r` is the residual evaluated in `Dual<T>`: its argument is `z` seeded in direction 0
/// (`Dual::variable(z, 0)`), and the parameters `θ` (of type `T`) are embedded as
/// `Dual::constant(θ)`. Each Newton step `z ← z − r/r_z` doubles the number of correct Taylor
/// orders (implicit function theorem), so `T::DEPTH + 1` steps from the exact value give all
/// derivatives carried by `T` exactly; the `f64` value itself is not changed beyond round-off.
pub fn polish<T: Scalar>(z0: f64, mut r: impl FnMut(Dual<T>) -> Dual<T>) -> T {
    let mut z = T::cst(z0);
    for _ in 0..=T::DEPTH {
        let rz = r(Dual::variable(z, 0));
        z = z - rz.v / rz.g[0];
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn brent_finds_cube_root_of_two() {
        // x³ = 2 ⇒ x = 2^(1/3) = 1.2599210498948732 (exact to double precision).
        let x = brent("test", |x| x * x * x - 2.0, 0.0, 2.0, 1e-15).unwrap();
        assert!((x - 2f64.powf(1.0 / 3.0)).abs() < 4e-16);
    }

    #[test]
    fn solve_increasing_brackets_from_far() {
        // e^y = 1e6 ⇒ y = ln 1e6, from y0 = 0 with unit steps (bracket expansion needed).
        let y = solve_increasing("test", |y| (y.exp() - 1e6, y.exp()), 0.0, 1.0).unwrap();
        assert!((y - 1e6f64.ln()).abs() < 1e-13);
    }

    #[test]
    fn polish_gives_implicit_derivatives() {
        // z³ + θ z − 1 = 0: dz/dθ = −z/(3z² + θ), d²z/dθ² by differentiating once more.
        let theta = 0.8;
        let z0 = brent("test", |z| z * z * z + theta * z - 1.0, 0.0, 1.0, 1e-16).unwrap();
        let th: Dual<Dual<f64>> = Dual::variable(Dual::variable(theta, 0), 0);
        let z = polish(z0, |z: Dual<Dual<Dual<f64>>>| {
            z * z * z + z * Dual::constant(th) - 1.0
        });
        let dz = -z0 / (3.0 * z0 * z0 + theta);
        // z'' = −(z' (3z²+θ) − z (6 z z' + 1)) / (3z²+θ)²
        let den = 3.0 * z0 * z0 + theta;
        let d2z = -(dz * den - z0 * (6.0 * z0 * dz + 1.0)) / (den * den);
        assert!((z.v.v - z0).abs() < 1e-15);
        assert!((z.g[0].v - dz).abs() < 1e-15, "{} {}", z.g[0].v, dz);
        assert!((z.g[0].g[0] - d2z).abs() < 1e-14, "{} {}", z.g[0].g[0], d2z);
    }
}
