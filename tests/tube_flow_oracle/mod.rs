//! Independent test oracle for the tube-flow kernel (docs/rheology.md §2.4, "independent test
//! oracle"): its own copy of the Carreau law, its own Gauss–Legendre nodes (computed here by
//! Newton on the Legendre polynomial, not copied from the library's table), composite
//! quadrature in g on [0, 1/λ] and in y = ln g on [ln(1/λ), ln g_w], and bisection for every
//! inverse. Shares no code with `vertebrox::physics::tube_flow`.

#![allow(dead_code)]

/// Carreau parameters (SI), independent of `vertebrox::physics::carreau`.
#[derive(Debug, Clone, Copy)]
pub struct Fluid {
    pub mu0: f64,
    pub mu_inf: f64,
    pub lam: f64,
    pub n: f64,
}

impl Fluid {
    pub fn mu(&self, g: f64) -> f64 {
        let s = 1.0 + (self.lam * g).powi(2);
        self.mu_inf + (self.mu0 - self.mu_inf) * s.powf(0.5 * (self.n - 1.0))
    }
    pub fn tau(&self, g: f64) -> f64 {
        g * self.mu(g)
    }
    /// τ'(g) = μ_∞ + D s^(m−1)(1 + nλ²g²) (docs/rheology.md §1).
    pub fn dtau(&self, g: f64) -> f64 {
        let x = (self.lam * g).powi(2);
        let s = 1.0 + x;
        self.mu_inf
            + (self.mu0 - self.mu_inf) * s.powf(0.5 * (self.n - 1.0) - 1.0) * (1.0 + self.n * x)
    }
    /// Inverse of τ by bisection in ln g (200 halvings of a bracket [τ/μ_0, τ/μ_∞ or ×1e12]).
    pub fn g_of_tau(&self, tau: f64) -> f64 {
        let lo0 = tau / self.mu0;
        let hi0 = if self.mu_inf > 0.0 {
            tau / self.mu_inf
        } else {
            lo0 * 1e15
        };
        bisect_ln(lo0, hi0, |g| self.tau(g) - tau)
    }
}

/// Root of an increasing f on [lo, hi] by bisection in ln g.
pub fn bisect_ln(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (mut a, mut b) = (lo.ln(), hi.ln());
    for _ in 0..200 {
        let c = 0.5 * (a + b);
        if f(c.exp()) < 0.0 {
            a = c;
        } else {
            b = c;
        }
    }
    (0.5 * (a + b)).exp()
}

/// Gauss–Legendre nodes and weights on [−1, 1] by Newton iteration on P_N.
pub fn gauss_legendre(npts: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; npts];
    let mut w = vec![0.0; npts];
    for i in 0..npts {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (npts as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            // Three-term recurrence for P_N(z) and its derivative.
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=npts {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = npts as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// Composite 20-point GL of f over [a, b] with `panels` equal panels.
pub fn composite(f: &dyn Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    let (x, w) = gauss_legendre(20);
    let h = (b - a) / panels as f64;
    let mut sum = 0.0;
    for p in 0..panels {
        let c = a + (p as f64 + 0.5) * h;
        for k in 0..x.len() {
            sum += w[k] * f(c + 0.5 * h * x[k]);
        }
    }
    sum * 0.5 * h
}

/// ∫₀^{g_w} f(g) dg split at 1/λ: 8 panels in g below, panels of width 0.25 in y = ln g above.
pub fn integral_log_split(fl: &Fluid, f: &dyn Fn(f64) -> f64, g_w: f64) -> f64 {
    let g_c = if fl.lam > 0.0 {
        g_w.min(1.0 / fl.lam)
    } else {
        g_w
    };
    let mut sum = composite(f, 0.0, g_c, 8);
    if g_w > g_c {
        let (a, b) = (g_c.ln(), g_w.ln());
        let panels = ((b - a) / 0.25).ceil().max(1.0) as usize;
        sum += composite(&|y: f64| y.exp() * f(y.exp()), a, b, panels);
    }
    sum
}

/// ū(g_w) = R J/τ_w³ with J = ∫ τ² g τ' dg (docs/rheology.md (2.1)).
pub fn mean_velocity(fl: &Fluid, r: f64, g_w: f64) -> f64 {
    let j = integral_log_split(fl, &|g| fl.tau(g).powi(2) * g * fl.dtau(g), g_w);
    r * j / fl.tau(g_w).powi(3)
}

/// ⟨μ⟩(g_w) = (2/τ_w²) ∫ τ μ τ' dg (docs/rheology.md (2.2)).
pub fn area_mean_viscosity(fl: &Fluid, g_w: f64) -> f64 {
    let i = integral_log_split(fl, &|g| fl.tau(g) * fl.mu(g) * fl.dtau(g), g_w);
    2.0 * i / fl.tau(g_w).powi(2)
}

/// Pipe flow rate from G: τ_w = RG/2, Q = πR²ū (docs/rheology.md §3.1).
pub fn pipe_flow_rate(fl: &Fluid, r: f64, grad: f64) -> (f64, f64) {
    let g_w = fl.g_of_tau(0.5 * r * grad);
    (
        g_w,
        std::f64::consts::PI * r * r * mean_velocity(fl, r, g_w),
    )
}

/// Slit flow per width from G: τ_w = BG, q = (2B²/τ_w²)∫ g² μ τ' dg (docs/rheology.md §3.3).
pub fn slit_flow_rate(fl: &Fluid, b: f64, grad: f64) -> f64 {
    let tau_w = b * grad;
    let g_w = fl.g_of_tau(tau_w);
    let i = integral_log_split(fl, &|g| g * g * fl.mu(g) * fl.dtau(g), g_w);
    2.0 * b * b * i / (tau_w * tau_w)
}

/// Variant A wall shear rate: bisection on ū(g_w) = u over [4u/R, 4u/R·1e8].
pub fn wall_rate_variant_a(fl: &Fluid, r: f64, u: f64) -> f64 {
    let g0 = 4.0 * u / r;
    bisect_ln(g0 * 0.5, g0 * 1e8, |g| mean_velocity(fl, r, g) - u)
}

/// Variant B wall shear rate: bisection on τ(g)R/(4⟨μ⟩(g)) = u.
pub fn wall_rate_variant_b(fl: &Fluid, r: f64, u: f64) -> f64 {
    let g0 = 4.0 * u / r;
    bisect_ln(g0 * 0.5, g0 * 1e8, |g| {
        fl.tau(g) * r / (4.0 * area_mean_viscosity(fl, g)) - u
    })
}
