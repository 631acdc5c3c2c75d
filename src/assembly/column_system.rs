//! The box scheme of a one-dimensional column (the Buckley–Leverett geometry): rigid skeleton,
//! two fluids, one (p, s) pair per station.
//!
//! On the one-cell-thick hexahedral column of [`crate::mesh::column::column`] with no-flow
//! lateral walls and data that depend on x alone, the four vertices of a station carry the same
//! values, a box face normal to y or z carries no flux (the Q1 gradient has no lateral
//! component), and each of a station's four box balances is a quarter of the balance of the
//! station's 1D control volume `[x_i − h/2, x_i + h/2] ∩ [0, L]` of cross-section A: the
//! hexahedral scheme of [`super::tpm_system::TpmSystem`] *is* this scheme, with four copies of
//! every unknown and the work of 3D cells (twelve faces with gradients of eight vertices per
//! cell). This system solves it with one pair of unknowns per station and one two-point flux
//! per cell, built from the same pieces: Brooks–Corey at the upwind station (full upwinding by
//! the sign of the flux), the fluid laws' flux closure at |∇p| = |p_{i+1} − p_i| / h,
//! lumped storage, Dirichlet rows, the same saturation step map and the same per-phase volume
//! accounting for the balance test. `tests/column_system.rs` checks it against the hexahedral column.
//!
//! The unknowns of station i are p at 2i and s (marrow saturation) at 2i + 1, the layout of
//! the hexahedral system's vertex blocks, so that Newton and its scaling act on it as on the
//! column's vertices; its Jacobian is block tridiagonal, which `linear_solver = cpr` solves by
//! its exact block LU ([`crate::solver::block_tridiagonal`]).

use super::tpm_system::{
    phase_states, saturation_step, saturation_step_limit, AssemblyOptions, FaceViscosity,
    PhaseRates,
};
use super::transport_sweep::{solve_decreasing, upwind_order};
use crate::error::{Error, Result};
use crate::mesh::column::validate_column;
use crate::mesh::structured_box::BOX_TAGS;
use crate::problem::{BoundaryCondition, Field, FieldValue, Mechanics, Phases, Problem};
use crate::solver::csc_matrix::CscMatrix;
use crate::solver::newton::NonlinearSystem;
use crate::time::adaptive_euler::SteppedSystem;

/// Tag of the inflow end x = 0.
pub const INLET_TAG: &str = "x_min";
/// Tag of the outflow end x = L.
pub const OUTLET_TAG: &str = "x_max";

/// A constrained unknown: its index and value.
#[derive(Debug, Clone)]
struct Fixed {
    dof: usize,
    value: FieldValue,
}

/// The column's nonlinear system of one implicit Euler step (see the module docs).
pub struct ColumnSystem<'a> {
    problem: &'a Problem,
    options: AssemblyOptions,
    /// Cells.
    n: usize,
    /// Cell length \[m\].
    h: f64,
    /// Cross-section \[m²\].
    area: f64,
    /// Control volume of each station \[m³\].
    volume: Vec<f64>,
    fixed: Vec<Fixed>,
    is_fixed: Vec<bool>,
    /// Injection rate into station 0's cement balance \[m³/s\] (0: none).
    injection_m3_per_s: f64,
    pattern: CscMatrix,
    /// State at the start of the step.
    pub x_old: Vec<f64>,
    /// Time at the end of the step \[s\].
    pub time_s: f64,
    /// Step length \[s\] (∞: steady).
    pub dt_s: f64,
    rates: [PhaseRates; 2],
    /// Rheology closure evaluations so far.
    pub closure_calls: u64,
}

impl<'a> ColumnSystem<'a> {
    /// The column of `n` cells on `[0, length_m]` with cross-section `area_m2` for `problem`:
    /// a rigid skeleton, two fluids, one material, no volume sources, boundary conditions on
    /// [`INLET_TAG`] and [`OUTLET_TAG`] alone (the lateral walls are closed: a condition on
    /// them would make the flow three-dimensional).
    pub fn new(
        n: usize,
        length_m: f64,
        area_m2: f64,
        problem: &'a Problem,
        options: AssemblyOptions,
    ) -> Result<Self> {
        validate_column(n, length_m)?;
        if !(area_m2.is_finite() && area_m2 > 0.0) {
            return Err(Error::invalid(
                "area_m2",
                area_m2,
                "a finite positive cross-section in square metres",
            ));
        }
        let unsupported = |what: String| {
            Err(Error::numerical(
                "column system",
                format!("the 1D column solves a rigid skeleton with two fluids, one material and no volume sources: {what}"),
            ))
        };
        if problem.physics.mechanics != Mechanics::Rigid {
            return unsupported(format!(
                "mechanics = {:?}, expected Rigid (the skeleton is not rigid)",
                problem.physics.mechanics
            ));
        }
        if !matches!(problem.physics.phases, Phases::Two { .. }) {
            return unsupported("phases = single (one fluid), expected two".into());
        }
        if problem.materials.len() != 1 {
            return unsupported(format!("{} materials, expected 1", problem.materials.len()));
        }
        if problem.sources.is_some() {
            return unsupported("volume sources given, expected none".into());
        }
        let h = length_m / n as f64;
        let stations = n + 1;
        let volume: Vec<f64> = (0..stations)
            .map(|i| {
                if i == 0 || i == n {
                    0.5 * h * area_m2
                } else {
                    h * area_m2
                }
            })
            .collect();
        let len = 2 * stations;
        let mut is_fixed = vec![false; len];
        let mut fixed = Vec::new();
        let mut injection_m3_per_s = 0.0;
        for bc in &problem.boundary {
            let station = match bc.tag() {
                INLET_TAG => 0,
                OUTLET_TAG => n,
                // No displacement unknowns (as in the hexahedral system with a rigid skeleton):
                // tractions and displacement conditions on any of the column's tags are ignored.
                wall if BOX_TAGS.contains(&wall)
                    && matches!(
                        bc,
                        BoundaryCondition::Traction { .. }
                            | BoundaryCondition::Dirichlet {
                                field: Field::Displacement(_),
                                ..
                            }
                    ) =>
                {
                    continue;
                }
                wall if BOX_TAGS.contains(&wall) => {
                    return Err(Error::invalid(
                        "boundary condition tag",
                        wall,
                        format!("'{INLET_TAG}' or '{OUTLET_TAG}' for a flow condition (the 1D column's lateral walls are closed)"),
                    ));
                }
                other => {
                    return Err(Error::Mesh {
                        message: format!(
                            "boundary condition on unknown tag '{other}': the column's tags are {BOX_TAGS:?}"
                        ),
                    });
                }
            };
            match bc {
                BoundaryCondition::Dirichlet { field, value, .. } => {
                    let dof = match field {
                        Field::Pressure => 2 * station,
                        Field::Saturation => 2 * station + 1,
                        _ => continue, // displacement: none with a rigid skeleton
                    };
                    if !is_fixed[dof] {
                        is_fixed[dof] = true;
                        fixed.push(Fixed {
                            dof,
                            value: value.clone(),
                        });
                    }
                }
                BoundaryCondition::Injection { rate_m3_per_s, .. } => {
                    if station != 0 {
                        return Err(Error::numerical(
                            "column system",
                            format!(
                                "injection on '{OUTLET_TAG}': the column injects at '{INLET_TAG}'"
                            ),
                        ));
                    }
                    injection_m3_per_s += rate_m3_per_s;
                }
                BoundaryCondition::Traction { .. } => {}
            }
        }
        Ok(ColumnSystem {
            problem,
            options,
            n,
            h,
            area: area_m2,
            volume,
            fixed,
            is_fixed,
            injection_m3_per_s,
            pattern: block_tridiagonal_pattern(stations),
            x_old: vec![0.0; len],
            time_s: 0.0,
            dt_s: f64::INFINITY,
            rates: [PhaseRates::default(); 2],
            closure_calls: 0,
        })
    }

    /// Stations (cells + 1).
    pub fn stations(&self) -> usize {
        self.n + 1
    }

    /// Position of station `i` \[m\] (on the axis: the point at which field values are
    /// evaluated).
    pub fn station_point(&self, i: usize) -> [f64; 3] {
        [i as f64 * self.h, 0.0, 0.0]
    }

    /// Volume rates of the two phases at the last evaluated state (cement, marrow).
    pub fn phase_rates(&self) -> [PhaseRates; 2] {
        self.rates
    }

    /// True if unknown `dof` carries a Dirichlet condition.
    pub fn is_fixed(&self, dof: usize) -> bool {
        self.is_fixed[dof]
    }

    /// The initial state of the problem with the Dirichlet values at t = 0.
    pub fn initial_state(&self) -> Vec<f64> {
        let ini = &self.problem.initial;
        let mut x = vec![0.0; 2 * self.stations()];
        for i in 0..self.stations() {
            let at = self.station_point(i);
            x[2 * i] = ini.pressure.eval(at, 0.0);
            x[2 * i + 1] = ini.saturation.eval(at, 0.0);
        }
        self.impose_dirichlet(&mut x, 0.0);
        x
    }

    /// Overwrite the constrained unknowns of `x` with their Dirichlet values at time `t`.
    pub fn impose_dirichlet(&self, x: &mut [f64], t: f64) {
        for f in &self.fixed {
            x[f.dof] = f.value.eval(self.station_point(f.dof / 2), t);
        }
    }

    /// The marrow saturation of every station.
    pub fn saturations(&self, x: &[f64]) -> Vec<f64> {
        (0..self.stations()).map(|i| x[2 * i + 1]).collect()
    }

    /// Newton's first guess of the step's saturations by a transport sweep (see
    /// [`super::transport_sweep`]): the cement balance of each station without a condition
    /// on its pressure or saturation solved for its saturation in the order of the flow, with
    /// the total volume flux and |∇p| of every cell held at their values at the start of the
    /// step ([`SteppedSystem::set_step`]'s `x_old`). The pressures and the constrained
    /// unknowns of `x` are left alone. Nothing to do for a steady step (no storage).
    ///
    /// On an injection-driven column (a rate at the inlet, the pressure fixed at the outlet
    /// only) the total flux of every cell is the injection rate at any state that satisfies
    /// the total balance (incompressible fluids, rigid skeleton, no sources). So with
    /// Newtonian fluids, whose fractional flow depends on the upwind saturation alone, and a
    /// start state that satisfies the total balance, the sweep's saturations are the step's
    /// solution where no cell's flow reverses and no station has its pressure alone
    /// constrained (such a station keeps its guess), and Newton only corrects the pressures.
    /// Otherwise (shear-thinning cement, a pressure-driven column whose total flux changes
    /// with the saturations) the guess is near the solution, not on it.
    pub fn transport_guess(&mut self, x: &mut [f64]) -> Result<()> {
        if !(self.dt_s.is_finite() && self.dt_s > 0.0) {
            return Ok(());
        }
        let mat = self.problem.materials[0];
        let (k_perm, n0) = (mat.permeability_m2, mat.porosity);
        let phases = &self.problem.physics.phases;
        let closure_params = self.options.closure;
        let (n, h, area) = (self.n, self.h, self.area);
        let closure_calls = std::cell::Cell::new(0u64);
        // Both fluids' mobilities λ = k_r/μ at a cell of |∇p| `g` from the upwind saturation
        // `s`, and their derivatives in s.
        let mobilities = |c: usize, s: f64, g: f64| -> Result<([f64; 2], [f64; 2])> {
            let mut lam = [0.0; 2];
            let mut dlam = [0.0; 2];
            for (ph, state) in phase_states(phases, s).iter().enumerate() {
                if state.kr == 0.0 && state.dkr == 0.0 {
                    continue;
                }
                closure_calls.set(closure_calls.get() + u64::from(!state.law.is_newtonian()));
                let visc = FaceViscosity::of(
                    state.law,
                    state.kr,
                    n0 * state.sb.max(0.0),
                    k_perm,
                    g,
                    &closure_params,
                )
                .map_err(|e| Error::numerical("flux closure", format!("column cell {c}: {e}")))?;
                lam[ph] = state.kr / visc.mu;
                dlam[ph] = visc.d_lambda_d_s(state.kr, state.dkr, n0, state.dsb);
            }
            Ok((lam, dlam))
        };
        // The cement's fractional flow at a cell of |∇p| `g` from the upwind saturation `s`
        // and its derivative in s.
        let fraction = |c: usize, s: f64, g: f64| -> Result<(f64, f64)> {
            let (lam, dlam) = mobilities(c, s, g)?;
            let total = lam[0] + lam[1];
            if total <= 0.0 {
                return Ok((0.0, 0.0));
            }
            Ok((
                lam[0] / total,
                (dlam[0] * lam[1] - lam[0] * dlam[1]) / (total * total),
            ))
        };
        // The start state's fluxes: after the first step a converged state, whose total
        // fluxes satisfy the total balance, which the guess's extrapolated pressures do not
        // (at 1600 cells and a Courant number of 16: 969 Newton iterations over 60 steps from
        // the guess's fluxes, 120 from the start state's). The first step starts from the
        // initial state, whose fluxes satisfy it only for a steady flow (as the
        // Buckley–Leverett column's does); from another one the guess is poorer.
        let x_ref = &self.x_old;
        // Darcy flux without mobility −K ∇p A (station c → c + 1) and |∇p| of every cell; the
        // flow's order follows from their signs. The total mobility at the upwind station
        // (and so the total flux) is needed only where cement flows, and computed there.
        let mut darcy = vec![0.0; n];
        let mut grad = vec![0.0; n];
        let mut edges = Vec::with_capacity(n);
        for c in 0..n {
            let gp = (x_ref[2 * c + 2] - x_ref[2 * c]) / h;
            darcy[c] = -k_perm * gp * area;
            grad[c] = gp.abs();
            if darcy[c] > 0.0 {
                edges.push((c, c + 1));
            } else if darcy[c] < 0.0 {
                edges.push((c + 1, c));
            }
        }
        // |total flux| of cell c at the start state.
        let total_flux = |c: usize| -> Result<f64> {
            let up = if darcy[c] >= 0.0 { c } else { c + 1 };
            let (lam, _) = mobilities(c, x_ref[2 * up + 1], grad[c])?;
            Ok((lam[0] + lam[1]) * darcy[c].abs())
        };
        // Flow from station 0 to n on every cell (the injection case): the stations' order.
        let order = if edges.len() == n && edges.iter().enumerate().all(|(c, e)| e.0 == c) {
            (0..=n).collect()
        } else {
            // A path's flow graph has no cycle.
            upwind_order(n + 1, &edges).ok_or_else(|| {
                Error::numerical("transport sweep", "the column's flow graph has a cycle")
            })?
        };
        let inv_dt = 1.0 / self.dt_s;
        // The cement flux |F| f of each cell at its upwind station's swept saturation,
        // recorded when that station is solved (NaN where it is not: a constrained upwind
        // station, or a solve that returned no root; the downstream station evaluates it).
        let mut cell_cement_flux = vec![f64::NAN; n];
        for i in order {
            let (pi, si) = (2 * i, 2 * i + 1);
            // A station whose saturation is constrained, or whose cement balance a pressure
            // condition replaces, keeps its guess.
            if self.is_fixed[si] || self.is_fixed[pi] {
                continue;
            }
            let s_old = self.x_old[si];
            // Cells of the station: (cell, outward sign: +1 when the cell's flux leaves i).
            let cells = [(i.wrapping_sub(1), -1.0), (i, 1.0)];
            let mut inflow = 0.0;
            let mut outflow_cells = [None; 2];
            for (k, &(c, sign)) in cells.iter().enumerate() {
                if c >= n {
                    continue;
                }
                let q = sign * darcy[c];
                if q > 0.0 {
                    outflow_cells[k] = Some(c);
                } else if q < 0.0 {
                    let up = if sign > 0.0 { c + 1 } else { c };
                    let s_up = x[2 * up + 1];
                    inflow += if s_up == 1.0 {
                        0.0 // no cement at the upwind station: k_r^C(1) = 0
                    } else if cell_cement_flux[c].is_nan() {
                        total_flux(c)? * fraction(c, s_up, grad[c])?.0
                    } else {
                        cell_cement_flux[c]
                    };
                }
            }
            let injection = if i == 0 { self.injection_m3_per_s } else { 0.0 };
            // A station the cement has not reached and does not reach in the step: the root
            // is s = 1 exactly (no storage change, no cement in or out).
            if inflow == 0.0 && injection == 0.0 && s_old == 1.0 {
                x[si] = 1.0;
                for c in outflow_cells.iter().flatten() {
                    cell_cement_flux[*c] = 0.0;
                }
                continue;
            }
            let mut outflow = [(0, 0.0); 2];
            let mut n_out = 0;
            for c in outflow_cells.iter().flatten() {
                outflow[n_out] = (*c, total_flux(*c)?);
                n_out += 1;
            }
            let outflow = &outflow[..n_out];
            let v = self.volume[i] * n0 * inv_dt;
            // The cement balance, a decreasing function of s, recording the outflow cells'
            // fractions of its last evaluation.
            let last = std::cell::Cell::new([0.0; 2]);
            let balance = |s: f64| -> Result<(f64, f64)> {
                let (mut val, mut der) = (-v * (s - s_old), -v);
                let mut fractions = [0.0; 2];
                for (k, &(c, q)) in outflow.iter().enumerate() {
                    let (f, df) = fraction(c, s, grad[c])?;
                    fractions[k] = f;
                    val += q * f;
                    der += q * df;
                }
                last.set(fractions);
                Ok((val - inflow - injection, der))
            };
            // The root is the point of the last evaluation (solve_decreasing's contract); no
            // root (a non-finite balance): the station keeps its guess.
            if let Some(s) = solve_decreasing(x[si], balance)? {
                x[si] = s;
                let fractions = last.get();
                for (k, &(c, q)) in outflow.iter().enumerate() {
                    cell_cement_flux[c] = q * fractions[k];
                }
            }
        }
        self.closure_calls += closure_calls.get();
        Ok(())
    }

    fn assemble(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        mut jac: Option<&mut CscMatrix>,
    ) -> Result<()> {
        r.iter_mut().for_each(|v| *v = 0.0);
        if let Some(j) = jac.as_deref_mut() {
            j.values.iter_mut().for_each(|v| *v = 0.0);
        }
        let mat = self.problem.materials[0];
        let (k_perm, n0) = (mat.permeability_m2, mat.porosity);
        let inv_dt = if self.dt_s.is_finite() {
            1.0 / self.dt_s
        } else {
            0.0
        };
        let mut rates = [PhaseRates::default(); 2];
        let fixed = &self.is_fixed;
        macro_rules! jadd {
            ($r:expr, $c:expr, $v:expr) => {
                if let Some(j) = jac.as_deref_mut() {
                    j.values[position(&j.col_ptr, $r, $c)] += $v;
                }
            };
        }
        // Storage (mass-lumped): −|B| n (s − s_old)/Δt in the cement row, + in the marrow row.
        for i in 0..self.stations() {
            let (pi, si) = (2 * i, 2 * i + 1);
            let v = self.volume[i] * n0 * inv_dt;
            let ds = x[si] - self.x_old[si];
            r[pi] -= v * ds;
            r[si] += v * ds;
            if !fixed[pi] {
                rates[0].storage -= v * ds;
            }
            if !fixed[si] {
                rates[1].storage += v * ds;
            }
            jadd!(pi, si, -v);
            jadd!(si, si, v);
        }
        // One two-point flux per cell, fully upwind.
        let phases = &self.problem.physics.phases;
        let closure_params = self.options.closure;
        let (h, area) = (self.h, self.area);
        let mut closure_calls = 0u64;
        for c in 0..self.n {
            let (i, j) = (c, c + 1);
            let gp = (x[2 * j] - x[2 * i]) / h;
            let gnorm = gp.abs();
            let ft = -k_perm * gp * area;
            let up = if ft >= 0.0 { i } else { j };
            // ∂ft/∂p_i, ∂ft/∂p_j and the shape gradients ∂(∇p)/∂p_k.
            let dft = [k_perm * area / h, -k_perm * area / h];
            let gk = [-1.0 / h, 1.0 / h];
            let states = phase_states(phases, x[2 * up + 1]);
            for (ph, state) in states.iter().enumerate() {
                let (kr, dkr, sb, dsb) = (state.kr, state.dkr, state.sb, state.dsb);
                if kr == 0.0 && dkr == 0.0 {
                    continue; // no mobility at the upwind station, to first order too
                }
                closure_calls += u64::from(!state.law.is_newtonian());
                let visc = FaceViscosity::of(
                    state.law,
                    kr,
                    n0 * sb.max(0.0),
                    k_perm,
                    gnorm,
                    &closure_params,
                )
                .map_err(|e| Error::numerical("flux closure", format!("column cell {c}: {e}")))?;
                let (ri, rj) = (2 * i + ph, 2 * j + ph);
                let lam = kr / visc.mu;
                let flux = lam * ft;
                r[ri] += flux;
                r[rj] -= flux;
                let (fi, fj) = (fixed[ri], fixed[rj]);
                if fj && !fi {
                    rates[ph].outflow += flux;
                } else if fi && !fj {
                    rates[ph].outflow -= flux;
                }
                if jac.is_some() {
                    let dlam_dg = visc.d_lambda_d_grad_p(kr);
                    for (k, station) in [i, j].into_iter().enumerate() {
                        let mut d = lam * dft[k];
                        if gnorm > 0.0 && dlam_dg != 0.0 {
                            d += ft * dlam_dg * (gp * gk[k]) / gnorm;
                        }
                        jadd!(ri, 2 * station, d);
                        jadd!(rj, 2 * station, -d);
                    }
                    let d = ft * visc.d_lambda_d_s(kr, dkr, n0, dsb);
                    jadd!(ri, 2 * up + 1, d);
                    jadd!(rj, 2 * up + 1, -d);
                }
            }
        }
        self.closure_calls += closure_calls;
        // Injection of cement at the inlet station.
        if self.injection_m3_per_s != 0.0 {
            r[0] -= self.injection_m3_per_s;
            if !fixed[0] {
                rates[0].injection += self.injection_m3_per_s;
            }
        }
        // Dirichlet rows.
        for f in &self.fixed {
            let at = self.station_point(f.dof / 2);
            r[f.dof] = x[f.dof] - f.value.eval(at, self.time_s);
            if let Some(j) = jac.as_deref_mut() {
                let w = f.dof / 2;
                for col in 2 * w.saturating_sub(1)..(2 * (w + 2)).min(j.n) {
                    let p = position(&j.col_ptr, f.dof, col);
                    j.values[p] = 0.0;
                }
                j.values[position(&j.col_ptr, f.dof, f.dof)] = 1.0;
            }
        }
        self.rates = rates;
        Ok(())
    }
}

/// The CSC pattern of 2 × 2 blocks coupling each station with itself and its neighbours.
fn block_tridiagonal_pattern(stations: usize) -> CscMatrix {
    let n = 2 * stations;
    let mut col_ptr = Vec::with_capacity(n + 1);
    let mut row_idx = Vec::new();
    col_ptr.push(0);
    for col in 0..n {
        let w = col / 2;
        for v in w.saturating_sub(1)..(w + 2).min(stations) {
            row_idx.extend([2 * v, 2 * v + 1]);
        }
        col_ptr.push(row_idx.len());
    }
    let nnz = row_idx.len();
    CscMatrix {
        n,
        col_ptr,
        row_idx,
        values: vec![0.0; nnz],
    }
}

/// Position of entry (`row`, `col`) in [`block_tridiagonal_pattern`]: column `col`'s rows are
/// the two of each station from `max(w − 1, 0)` on, w = col / 2.
#[inline]
fn position(col_ptr: &[usize], row: usize, col: usize) -> usize {
    let first = (col / 2).saturating_sub(1);
    debug_assert!(
        row / 2 >= first && row / 2 <= col / 2 + 1,
        "({row}, {col}) outside the pattern"
    );
    col_ptr[col] + 2 * (row / 2 - first) + row % 2
}

impl NonlinearSystem for ColumnSystem<'_> {
    fn len(&self) -> usize {
        2 * self.stations()
    }

    fn evaluate(
        &mut self,
        x: &[f64],
        r: &mut [f64],
        jacobian: Option<&mut CscMatrix>,
    ) -> Result<()> {
        self.assemble(x, r, jacobian)
    }

    fn jacobian_pattern(&self) -> CscMatrix {
        self.pattern.clone()
    }

    fn variable_scale(&self) -> Vec<f64> {
        (0..self.len())
            .map(|k| {
                if k % 2 == 0 {
                    self.problem.pressure_scale_pa
                } else {
                    1.0
                }
            })
            .collect()
    }

    fn flow_blocks(&self) -> Option<(usize, usize)> {
        Some((2, 0))
    }

    fn balance_defect(&self) -> f64 {
        self.rates
            .iter()
            .map(PhaseRates::relative_defect)
            .fold(0.0, f64::max)
    }

    /// The saturation step map of the hexahedral system (see
    /// [`super::tpm_system::TpmSystem`]'s `trial_point`).
    fn trial_point(&self, x: &[f64], dx: &[f64], alpha: f64, out: &mut [f64]) {
        for ((o, xi), di) in out.iter_mut().zip(x).zip(dx) {
            *o = xi + alpha * di;
        }
        let Phases::Two {
            relative_permeability: bc,
            ..
        } = &self.problem.physics.phases
        else {
            return;
        };
        for i in 0..self.stations() {
            let k = 2 * i + 1;
            out[k] = saturation_step(bc, x[k], alpha * dx[k]);
        }
    }

    fn max_step(&self, _x: &[f64], dx: &[f64]) -> f64 {
        let max_ds = (0..self.stations()).fold(0.0f64, |m, i| m.max(dx[2 * i + 1].abs()));
        saturation_step_limit(self.options.max_saturation_change, max_ds)
    }
}

impl SteppedSystem for ColumnSystem<'_> {
    fn set_step(&mut self, x_old: &[f64], t_s: f64, dt_s: f64) {
        self.x_old.copy_from_slice(x_old);
        self.time_s = t_s;
        self.dt_s = dt_s;
    }

    fn impose_dirichlet_at(&self, x: &mut [f64], t_s: f64) {
        self.impose_dirichlet(x, t_s);
    }

    fn has_transport_sweep(&self) -> bool {
        true
    }

    fn transport_guess(&mut self, x: &mut [f64]) -> Result<()> {
        ColumnSystem::transport_guess(self, x)
    }
}
