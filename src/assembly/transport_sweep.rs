//! The pieces of a transport sweep: Newton's first guess of a step's saturations from the box
//! balances of one fluid taken one box at a time in the order of the flow, with the total
//! volume flux of every face held fixed.
//!
//! Ahead of a front the cement's relative permeability and its derivative vanish (Brooks–Corey,
//! k_r^C ~ (1 − s)^m with m > 1), so a Newton iteration from the start state of a step moves
//! the cement one box further: the linearised inflow of a box whose upwind neighbour holds no
//! cement is zero. At a Courant number of C the front crosses about C boxes in a step, which
//! costs at least C Newton iterations, more where the step fails and is retried in halves.
//! Held at fixed total fluxes F_f, the balances form a triangular system in the order of the
//! flow: the balance of box i,
//!
//! ```text
//! −V_i n (s_i − s_i^old)/Δt + Σ_out |F_f| f(s_i) − Σ_in |F_f| f(s_up(f)) − Q_i = 0,
//! ```
//!
//! with f = λ_C/(λ_C + λ_M) the cement's fractional flow at the face's |∇p| and Q_i the cement
//! injected into the box, is one scalar equation in s_i once its upwind neighbours are known
//! (a box whose cement balance a pressure condition replaces keeps its guess). It is
//! decreasing in s_i (the storage term falls and f falls with the marrow saturation), so
//! [`solve_decreasing`] finds its root on [0, 1]; a box without cement that none flows into
//! keeps s = 1 without a solve (its root exactly). The sweep moves the front
//! across all the boxes it reaches in the step at once; the monolithic Newton then corrects
//! the pressures (which the sweep leaves alone) and the coupling it neglected (total fluxes
//! that change with the saturations). It is a first guess only: the step's solution is the
//! monolithic system's, to Newton's tolerances.
//!
//! The 1D column system has the sweep
//! ([`super::column_system::ColumnSystem::transport_guess`]). The same sweep over the
//! sub-control-volume faces of the hexahedral system is not used. On the hexahedral
//! Buckley–Leverett column it gives the 1D column's two Newton iterations per step (400 cells,
//! CFL 4: 120 instead of 820 iterations, 0.10 instead of 0.44 s). On the built-in scenarios
//! (rigid skeleton) it costs more than it saves: vertebra-marrow 245 instead of 314 Newton
//! iterations but 2.78 instead of 2.01 s (the vertex solves' rheology closures took 15–29 ms
//! per sweep against 6.4 ms per Newton iteration), vertebra-marrow-carreau 300 instead of 390
//! iterations, 6.7 instead of 4.9 s, and foam-benchmark 578 instead of 537 iterations with 7
//! rejected steps instead of 2 (4.0 instead of 3.1 s). With the cement's shear-thinning
//! viscosity held at the start state's |∇p| the guess is off, and the pressures, which the
//! sweep leaves alone, carry most of those steps' nonlinearity.

/// An order of `nodes` nodes in which every node comes after the tails of its incoming `edges`
/// (tail, head), by Kahn's algorithm; `None` when the graph has a cycle, which no such order
/// has (a column's flow graph, a path, has none; on a general mesh a multipoint flux can form
/// one, and a sweep there would need the strongly connected components solved together).
pub fn upwind_order(nodes: usize, edges: &[(usize, usize)]) -> Option<Vec<usize>> {
    let mut indegree = vec![0u32; nodes];
    let mut start = vec![0usize; nodes + 1];
    for &(tail, head) in edges {
        indegree[head] += 1;
        start[tail + 1] += 1;
    }
    for k in 0..nodes {
        start[k + 1] += start[k];
    }
    let mut next = start.clone();
    let mut heads = vec![0usize; edges.len()];
    for &(tail, head) in edges {
        heads[next[tail]] = head;
        next[tail] += 1;
    }
    let mut order: Vec<usize> = (0..nodes).filter(|&k| indegree[k] == 0).collect();
    let mut done = 0;
    while done < order.len() {
        let tail = order[done];
        done += 1;
        for &head in &heads[start[tail]..start[tail + 1]] {
            indegree[head] -= 1;
            if indegree[head] == 0 {
                order.push(head);
            }
        }
    }
    (order.len() == nodes).then_some(order)
}

/// The root on [0, 1] of a decreasing function `f` (value and derivative at a point), by
/// Newton's method from `s0` safeguarded by bisection of a bracket; 0 when f(0) ≤ 0 and 1
/// when f(1) ≥ 0 (the root, if any, lies outside the interval). An end of the interval is
/// evaluated only when Newton's step leaves the bracket toward it, so a guess at the root
/// (a box the flow has not reached, s0 = 1) costs one evaluation; a bracket that Newton's
/// steps have not halved in two iterations (a multiple root: linear convergence) is bisected.
/// The point returned is the last one `f` was evaluated at, within 1e-13 of the root, so a
/// caller may keep what it computed there; `None` when `f` returned a non-finite value or
/// derivative (the caller keeps its guess). A non-finite `s0` starts at ½. Errors of `f` are
/// returned.
pub fn solve_decreasing<E>(
    s0: f64,
    mut f: impl FnMut(f64) -> std::result::Result<(f64, f64), E>,
) -> std::result::Result<Option<f64>, E> {
    /// Newton step (and bracket width) at which the root counts as found: far below the
    /// saturation's role in Newton's tests (the monolithic Newton that follows corrects the
    /// guess anyway).
    const TOL: f64 = 1e-13;
    /// Enough for bisection alone from [0, 1] to TOL (44 halvings) with the Newton steps
    /// between the forced ones.
    const MAX_ITERATIONS: u32 = 200;
    // The bracket [lo, hi] with f(lo) > 0 > f(hi), its ends evaluated on demand.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let (mut lo_known, mut hi_known) = (false, false);
    let mut s = if s0.is_finite() {
        s0.clamp(0.0, 1.0)
    } else {
        0.5
    };
    // Bracket width two iterations ago, and iterations since.
    let (mut width_before, mut since) = (f64::INFINITY, 0u32);
    let mut evaluated = s;
    for _ in 0..MAX_ITERATIONS {
        let (v, d) = f(s)?;
        evaluated = s;
        if !(v.is_finite() && d.is_finite()) {
            return Ok(None);
        }
        if v == 0.0 {
            return Ok(Some(s));
        }
        if v > 0.0 {
            if s == 1.0 {
                return Ok(Some(1.0));
            }
            lo = s;
            lo_known = true;
        } else {
            if s == 0.0 {
                return Ok(Some(0.0));
            }
            hi = s;
            hi_known = true;
        }
        let step = v / d;
        if (d < 0.0 && step.abs() <= TOL) || (lo_known && hi_known && hi - lo <= TOL) {
            return Ok(Some(s));
        }
        let mut bisect = false;
        if lo_known && hi_known {
            since += 1;
            if since == 2 {
                bisect = hi - lo > 0.5 * width_before;
                width_before = hi - lo;
                since = 0;
            }
        }
        let newton = s - step;
        s = if !bisect && d < 0.0 && newton > lo && newton < hi {
            newton
        } else if v > 0.0 && !hi_known {
            1.0 // the root lies above s: try the end first
        } else if v < 0.0 && !lo_known {
            0.0
        } else {
            0.5 * (lo + hi)
        };
    }
    // Not reached for a continuous f: every second iteration at least halves the bracket.
    Ok(Some(evaluated))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_follows_the_edges_and_refuses_cycles() {
        // A chain 3 → 1 → 0 → 2, an isolated node 4 and a duplicate edge.
        let order = upwind_order(5, &[(1, 0), (3, 1), (0, 2), (3, 1)]).unwrap();
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, vec![0, 1, 2, 3, 4]);
        let pos = |k: usize| order.iter().position(|&o| o == k).unwrap();
        assert!(pos(3) < pos(1) && pos(1) < pos(0) && pos(0) < pos(2));
        // A two-cycle 1 ⇄ 2 feeding 0: no order.
        assert_eq!(upwind_order(3, &[(1, 2), (2, 1), (2, 0)]), None);
        assert_eq!(upwind_order(0, &[]), Some(vec![]));
    }

    #[test]
    fn decreasing_roots_inside_and_at_the_ends() {
        // f(s) = 0.3 − s³ (root 0.3^(1/3)); Newton from either end and from the middle.
        let f = |s: f64| Ok::<_, ()>((0.3 - s * s * s, -3.0 * s * s));
        let root = 0.3f64.cbrt();
        for s0 in [0.0, 0.5, 1.0, f64::NAN] {
            let s = solve_decreasing(s0, f).unwrap().unwrap();
            assert!((s - root).abs() <= 1e-12, "from {s0}: {s}");
        }
        // Multiple roots, where Newton converges linearly (ratio (m − 1)/m) and the forced
        // bisection keeps the bracket shrinking: (0.5 − s)^m, m = 3 and 5.
        for m in [3, 5] {
            let s = solve_decreasing(0.9, |s: f64| {
                Ok::<_, ()>(((0.5 - s).powi(m), -f64::from(m) * (0.5 - s).powi(m - 1)))
            })
            .unwrap()
            .unwrap();
            assert!((s - 0.5).abs() <= 1e-12, "m {m}: {s}");
        }
        // Roots outside [0, 1] clip to the ends.
        assert_eq!(
            solve_decreasing(0.5, |s: f64| Ok::<_, ()>((-1.0 - s, -1.0))).unwrap(),
            Some(0.0)
        );
        assert_eq!(
            solve_decreasing(0.5, |s: f64| Ok::<_, ()>((2.0 - s, -1.0))).unwrap(),
            Some(1.0)
        );
        // Non-finite values: None (the caller keeps its guess).
        assert_eq!(
            solve_decreasing(0.5, |_| Ok::<_, ()>((f64::NAN, -1.0))).unwrap(),
            None
        );
        // Errors of f come back.
        assert_eq!(
            solve_decreasing(0.5, |_| Err::<(f64, f64), _>("bad")),
            Err("bad")
        );
    }

    /// The point returned is the last one evaluated (the column's sweep keeps the fractional
    /// flows it computed there), for interior roots, roots at the ends and clipped ones.
    #[test]
    fn decreasing_root_is_the_last_evaluated_point() {
        type Balance = fn(f64) -> (f64, f64);
        let cases: [(f64, Balance); 4] = [
            (0.9, |s| (0.3 - s * s * s, -3.0 * s * s)),
            (0.2, |s| ((0.5 - s).powi(3), -3.0 * (0.5 - s).powi(2))),
            (0.5, |s| (-1.0 - s, -1.0)),
            (1.0, |s| (1.0 - s, -1.0)),
        ];
        for (s0, g) in cases {
            let mut last = f64::NAN;
            let s = solve_decreasing(s0, |s| {
                last = s;
                Ok::<_, ()>(g(s))
            })
            .unwrap()
            .unwrap();
            assert_eq!(s.to_bits(), last.to_bits(), "from {s0}");
        }
    }
}
