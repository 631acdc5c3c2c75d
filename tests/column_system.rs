//! The one-dimensional column system (`assembly::column_system`) is the hexahedral box scheme
//! on the one-cell-thick column, reduced to one (p, s) pair per station.
//!
//! - At random states that are uniform over each station (pressures of a few MPa, saturations
//!   in (0.05, 0.95), an old state and dt = 0.1 s), for the Newtonian law and every upscaling
//!   model of the shear-thinning cement: each of a station's four vertex balances of the
//!   hexahedral system is a quarter of the station's 1D balance, and the hexahedral Jacobian
//!   summed over the four vertices of a station's columns is a quarter of the 1D Jacobian's
//!   entry (Dirichlet rows: equal). The two assemblies add the same terms in a different
//!   order (the hexahedral one four faces per cell, and zero-flux lateral faces), so they
//!   agree to round-off: 1e-11 of each row's ℓ1 norm in the scaled form Newton uses, where a
//!   modelling difference (a lost factor, another upwind choice, a missing derivative) is
//!   O(1). The hexahedral Jacobian is checked against finite differences in
//!   `tests/assembly_jacobian.rs`, so the 1D one is exact too.
//! - Whole runs of the Buckley–Leverett cross-check column (100 cells, CFL 1, 60 steps): the
//!   same steps and Newton iterations, the saturations within 1e-10 (each step solved to a
//!   scaled update of 1e-11; measured 5e-15), with a quarter of the unknowns.
//! - The transport sweep's first guess ([`ColumnSystem::transport_guess`]): with Newtonian
//!   fluids it is the step's solution (Newton confirms it in two iterations), with the
//!   shear-thinning cement near it; whole runs with it reach the same saturations. With the
//!   flow reversed (stations in Kahn's order), a free inlet saturation and an outlet with
//!   its pressure alone fixed, Newton from it reaches the same step.
//! - Newton with `linear_solver = cpr` solves the column's block tridiagonal system by its
//!   exact block LU, as the sparse LU does to round-off.
//! - Problems the reduction does not hold for are refused with the reason.

use std::sync::Arc;
use vertebrox::assembly::column_system::ColumnSystem;
use vertebrox::assembly::tpm_system::{AssemblyOptions, TpmSystem};
use vertebrox::fe::BoxGeometry;
use vertebrox::mesh::column::column;
use vertebrox::mesh::SplitMix64;
use vertebrox::physics::average_viscosity::{AverageViscosity, Variant};
use vertebrox::physics::brooks_corey::BrooksCorey;
use vertebrox::physics::capillary_bundle::CapillaryBundle;
use vertebrox::physics::carreau::Carreau;
use vertebrox::physics::flux_closure::FluidLaw;
use vertebrox::physics::hooke::LameParameters;
use vertebrox::physics::upscaling::Upscaling;
use vertebrox::problem::{
    BoundaryCondition, Field, FieldValue, InitialState, Material, Mechanics, Phases, Physics,
    Problem,
};
use vertebrox::solver::newton::NonlinearSystem;
use vertebrox::verification::crosscheck::buckley_leverett::{
    solve_scheme_at, solve_scheme_with, ColumnScheme,
};

const CELLS: usize = 24;
const LENGTH_M: f64 = 0.03;
const WIDTH_M: f64 = 0.004;

fn problem(upscaling: Option<Arc<dyn Upscaling>>) -> Problem {
    let cement = match upscaling {
        None => FluidLaw::newtonian(50.0).unwrap(),
        Some(u) => FluidLaw::new(Carreau::new(1930.0, 1.93, 1.38, 0.30).unwrap(), Some(u)).unwrap(),
    };
    Problem {
        physics: Physics {
            mechanics: Mechanics::Rigid,
            phases: Phases::Two {
                cement,
                marrow: FluidLaw::newtonian(2.0).unwrap(),
                relative_permeability: BrooksCorey::new(2.0).unwrap(),
            },
        },
        materials: vec![Material {
            permeability_m2: 2.1e-9,
            porosity: 0.8,
            lame: LameParameters::new(3.85e6, 5.77e6).unwrap(),
        }],
        boundary: vec![
            BoundaryCondition::Injection {
                tag: "x_min".into(),
                rate_m3_per_s: 1e-7,
            },
            BoundaryCondition::Dirichlet {
                tag: "x_min".into(),
                field: Field::Saturation,
                value: FieldValue::Constant(0.0),
            },
            BoundaryCondition::Dirichlet {
                tag: "x_max".into(),
                field: Field::Pressure,
                value: FieldValue::Constant(0.0),
            },
            BoundaryCondition::Dirichlet {
                tag: "x_max".into(),
                field: Field::Saturation,
                value: FieldValue::Constant(1.0),
            },
        ],
        sources: None,
        initial: InitialState::default(),
        pressure_scale_pa: 5e6,
    }
}

fn models() -> Vec<Option<Arc<dyn Upscaling>>> {
    vec![
        None,
        Some(Arc::new(CapillaryBundle::cannella())),
        Some(Arc::new(CapillaryBundle::hirasaki_pope())),
        Some(Arc::new(
            AverageViscosity::new(0.32e-3, Variant::A).unwrap(),
        )),
    ]
}

#[test]
fn one_dimensional_assembly_is_the_hexahedral_one_per_station() {
    let mesh = column(CELLS, LENGTH_M, WIDTH_M).unwrap();
    let geom = BoxGeometry::new(&mesh).unwrap();
    for (m, model) in models().into_iter().enumerate() {
        let problem = problem(model);
        let mut hex = TpmSystem::new(&mesh, &geom, &problem, AssemblyOptions::default()).unwrap();
        let mut line = ColumnSystem::new(
            CELLS,
            LENGTH_M,
            WIDTH_M * WIDTH_M,
            &problem,
            AssemblyOptions::default(),
        )
        .unwrap();
        let stations = CELLS + 1;
        assert_eq!(hex.len(), 4 * line.len());
        for seed in 0..3u64 {
            let mut rng = SplitMix64::new(1000 * m as u64 + seed);
            let mut x = vec![0.0; line.len()];
            let mut x_old = vec![0.0; line.len()];
            for i in 0..stations {
                x[2 * i] = 5e6 * (1.0 + rng.next_symmetric());
                x[2 * i + 1] = 0.5 + 0.45 * rng.next_symmetric();
                x_old[2 * i + 1] = 0.5 + 0.45 * rng.next_symmetric();
            }
            // The hexahedral state: vertex v lies on station v / 4 (`column`'s numbering).
            let spread = |y: &[f64]| -> Vec<f64> {
                (0..4 * stations)
                    .flat_map(|v| [y[2 * (v / 4)], y[2 * (v / 4) + 1]])
                    .collect()
            };
            let (xh, xh_old) = (spread(&x), spread(&x_old));
            line.x_old = x_old;
            hex.x_old = xh_old;
            (line.dt_s, line.time_s, hex.dt_s, hex.time_s) = (0.1, 1.0, 0.1, 1.0);
            let mut r1 = vec![0.0; line.len()];
            let mut j1 = line.jacobian_pattern();
            line.evaluate(&x, &mut r1, Some(&mut j1)).unwrap();
            let mut rh = vec![0.0; hex.len()];
            let mut jh = hex.jacobian_pattern();
            hex.evaluate(&xh, &mut rh, Some(&mut jh)).unwrap();
            let scale = line.variable_scale();
            // Row ℓ1 norms of the scaled 1D Jacobian and the hexahedral Jacobian summed over
            // each station's vertices (dense: 50 × 50).
            let n1 = line.len();
            let mut dense1 = vec![0.0; n1 * n1];
            for c in 0..n1 {
                for k in j1.col_ptr[c]..j1.col_ptr[c + 1] {
                    dense1[j1.row_idx[k] * n1 + c] += j1.values[k];
                }
            }
            let mut summed = vec![vec![0.0; n1 * n1]; 4];
            for c in 0..hex.len() {
                let (station_col, comp_col) = (c / 2 / 4, c % 2);
                for k in jh.col_ptr[c]..jh.col_ptr[c + 1] {
                    let row = jh.row_idx[k];
                    let (v, comp_row) = (row / 2, row % 2);
                    let r1d = 2 * (v / 4) + comp_row;
                    summed[v % 4][r1d * n1 + 2 * station_col + comp_col] += jh.values[k];
                }
            }
            for i in 0..n1 {
                let row_norm: f64 = (0..n1).map(|c| dense1[i * n1 + c].abs() * scale[c]).sum();
                let fixed = line.is_fixed(i);
                let factor = if fixed { 1.0 } else { 4.0 };
                for (copy, sum) in summed.iter().enumerate() {
                    let v = 4 * (i / 2) + copy;
                    let rh_i = rh[2 * v + i % 2];
                    let dr = (factor * rh_i - r1[i]).abs();
                    assert!(
                        dr <= 1e-11 * row_norm,
                        "model {m}, seed {seed}: residual row {i} (vertex {v}): {} vs {} (row norm {row_norm:.3e})",
                        factor * rh_i,
                        r1[i]
                    );
                    for c in 0..n1 {
                        let dj = (factor * sum[i * n1 + c] - dense1[i * n1 + c]).abs() * scale[c];
                        assert!(
                            dj <= 1e-11 * row_norm,
                            "model {m}, seed {seed}: Jacobian ({i}, {c}) (vertex {v}): {} vs {} (row norm {row_norm:.3e})",
                            factor * sum[i * n1 + c],
                            dense1[i * n1 + c]
                        );
                    }
                }
            }
            // The balance accounting is that of the whole column: the same volume rates, summed
            // in another order (round-off of ~1e-15 of the rates), so the relative defects
            // agree to 1e-9 of themselves (at a random state the defect is O(1)).
            assert!(
                (line.balance_defect() - hex.balance_defect()).abs()
                    <= 1e-9 * line.balance_defect().max(1e-300),
                "model {m}: balance defect {} vs {}",
                line.balance_defect(),
                hex.balance_defect()
            );
        }
    }
}

#[test]
fn buckley_leverett_runs_agree_with_the_hexahedral_column() {
    // Both without the 1D column's transport sweep (the hexahedral system has none): the same
    // Newton iterations from the same guesses.
    let line = solve_scheme_with(100, 1.0, ColumnScheme::OneDimensional, false).unwrap();
    let hex = solve_scheme_at(100, 1.0, ColumnScheme::Hexahedral).unwrap();
    assert_eq!(line.dofs * 4, hex.dofs);
    assert_eq!(
        (line.steps, line.rejected_steps),
        (hex.steps, hex.rejected_steps)
    );
    assert_eq!(line.newton_iterations, hex.newton_iterations);
    let diff = line
        .cement_saturation
        .iter()
        .zip(&hex.cement_saturation)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!(
        "1D {:.3} s, hexahedral {:.3} s, {} Newton iterations each, max |Δs_C| = {diff:.1e}",
        line.wall_seconds, hex.wall_seconds, line.newton_iterations
    );
    assert!(diff <= 1e-10, "max |Δs_C| = {diff:e}");
}

/// One implicit Euler step of the column (Newtonian cement, viscosity ratio 25, from the
/// marrow-filled column) with `linear_solver = cpr`, which on this block tridiagonal system is
/// the exact block LU (no GMRES, no sparse LU), and with `direct` (the sparse LU with
/// pivoting of every Jacobian): the same Newton iterations and states to round-off of the
/// linear solves (relative 1e-12 of the largest pressure and in saturation; both solve each
/// iteration exactly and Newton stops at a scaled update of 1e-11).
#[test]
fn column_newton_takes_the_block_tridiagonal_lu() {
    use vertebrox::solver::newton::{LinearSolverChoice, Newton, NewtonParams};
    use vertebrox::time::adaptive_euler::SteppedSystem;
    let problem = problem(None);
    let area = WIDTH_M * WIDTH_M;
    let step = |choice| {
        let mut sys =
            ColumnSystem::new(CELLS, LENGTH_M, area, &problem, AssemblyOptions::default()).unwrap();
        let x0 = sys.initial_state();
        let dt = 0.05; // the front crosses about five of the 24 cells
        sys.set_step(&x0, dt, dt);
        let mut x = x0.clone();
        sys.impose_dirichlet_at(&mut x, dt);
        let params = NewtonParams {
            linear_solver: choice,
            residual_tol: 1e-12,
            update_tol: 1e-11,
            max_iterations: 100,
            ..NewtonParams::default()
        };
        let mut newton = Newton::new(&sys, params);
        let info = newton.solve(&mut sys, &mut x).unwrap();
        (x, info)
    };
    let (x_lu, lu) = step(LinearSolverChoice::Direct);
    let (x_bt, bt) = step(LinearSolverChoice::Cpr);
    eprintln!(
        "direct: {} iterations, {} sparse LUs; cpr: {} iterations, {} factorizations, {} GMRES",
        lu.iterations,
        lu.flow_lu_factorizations,
        bt.iterations,
        bt.factorizations,
        bt.krylov_iterations
    );
    assert!(lu.iterations > 1, "a nonlinear step");
    assert_eq!(lu.flow_lu_factorizations, lu.iterations);
    assert_eq!(bt.iterations, lu.iterations);
    assert_eq!(bt.krylov_iterations, 0, "GMRES taken");
    assert_eq!(bt.flow_lu_factorizations, 0, "sparse LU taken");
    assert_eq!(
        bt.factorizations, bt.iterations,
        "one block LU per iteration"
    );
    let p_max = x_lu.iter().step_by(2).fold(0.0f64, |m, v| m.max(v.abs()));
    for (k, (a, b)) in x_bt.iter().zip(&x_lu).enumerate() {
        let scale = if k % 2 == 0 { p_max } else { 1.0 };
        assert!((a - b).abs() <= 1e-12 * scale, "unknown {k}: {a} vs {b}");
    }
}

#[test]
fn problems_outside_the_reduction_are_refused() {
    let base = problem(None);
    let refuse = |p: &Problem, what: &str| {
        let e = ColumnSystem::new(CELLS, LENGTH_M, 1e-5, p, AssemblyOptions::default())
            .err()
            .unwrap_or_else(|| panic!("{what}: accepted"));
        eprintln!("{what}: {e}");
        e.to_string()
    };
    let mut coupled = base.clone();
    coupled.physics.mechanics = Mechanics::Coupled;
    assert!(refuse(&coupled, "coupled").contains("not rigid"));
    let mut single = base.clone();
    single.physics.phases = Phases::Single {
        fluid: FluidLaw::newtonian(1.0).unwrap(),
    };
    assert!(refuse(&single, "single").contains("one fluid"));
    let mut lateral = base.clone();
    lateral.boundary.push(BoundaryCondition::Dirichlet {
        tag: "y_min".into(),
        field: Field::Pressure,
        value: FieldValue::Constant(0.0),
    });
    assert!(refuse(&lateral, "lateral").contains("y_min"));
    let mut unknown = base.clone();
    unknown.boundary.push(BoundaryCondition::Traction {
        tag: "foo".into(),
        traction_pa: [0.0, 0.0, 1.0],
    });
    assert!(refuse(&unknown, "unknown tag").contains("'foo'"));
    // Tractions and displacement conditions on the column's own tags are ignored (no
    // displacement unknowns), as in the hexahedral system with a rigid skeleton.
    let mut mechanical = base.clone();
    mechanical.boundary.push(BoundaryCondition::Traction {
        tag: "y_min".into(),
        traction_pa: [0.0, 0.0, 1.0],
    });
    mechanical.boundary.push(BoundaryCondition::Dirichlet {
        tag: "z_max".into(),
        field: Field::Displacement(2),
        value: FieldValue::Constant(0.0),
    });
    ColumnSystem::new(
        CELLS,
        LENGTH_M,
        1e-5,
        &mechanical,
        AssemblyOptions::default(),
    )
    .expect("mechanical conditions are ignored");
    let mut two = base.clone();
    two.materials.push(two.materials[0]);
    assert!(refuse(&two, "materials").contains("2 materials"));
    let e = ColumnSystem::new(0, LENGTH_M, 1e-5, &base, AssemblyOptions::default())
        .err()
        .unwrap();
    assert!(e.to_string().contains("column cells"), "{e}");
}

/// A second column step of `dt` = 0.05 s from the converged first one, solved by Newton
/// (residual 1e-12, scaled update 1e-11) from the start state and from the transport sweep's
/// guess.
struct SweptStep {
    /// The start state (the first step's solution).
    start: Vec<f64>,
    /// The solution from the start state and its Newton iterations.
    plain: Vec<f64>,
    plain_iterations: u32,
    /// The sweep's guess, the solution from it and its Newton iterations.
    guess: Vec<f64>,
    swept: Vec<f64>,
    swept_iterations: u32,
}

impl SweptStep {
    fn of(problem: &Problem) -> SweptStep {
        use vertebrox::solver::newton::{Newton, NewtonParams};
        use vertebrox::time::adaptive_euler::SteppedSystem;
        let area = WIDTH_M * WIDTH_M;
        let mut sys =
            ColumnSystem::new(CELLS, LENGTH_M, area, problem, AssemblyOptions::default()).unwrap();
        let params = NewtonParams {
            residual_tol: 1e-12,
            update_tol: 1e-11,
            max_iterations: 100,
            ..NewtonParams::default()
        };
        let mut newton = Newton::new(&sys, params);
        let dt = 0.05;
        let x0 = sys.initial_state();
        sys.set_step(&x0, dt, dt);
        let mut start = x0.clone();
        newton.solve(&mut sys, &mut start).unwrap();
        sys.set_step(&start, 2.0 * dt, dt);
        let mut plain = start.clone();
        let plain_iterations = newton.solve(&mut sys, &mut plain).unwrap().iterations;
        let mut swept = start.clone();
        sys.transport_guess(&mut swept).unwrap();
        let guess = swept.clone();
        let swept_iterations = newton.solve(&mut sys, &mut swept).unwrap().iterations;
        SweptStep {
            start,
            plain,
            plain_iterations,
            guess,
            swept,
            swept_iterations,
        }
    }

    /// Largest saturation change of the guess from the start state over the stations.
    fn moved(&self) -> f64 {
        (0..=CELLS)
            .map(|i| (self.guess[2 * i + 1] - self.start[2 * i + 1]).abs())
            .fold(0.0f64, f64::max)
    }

    /// Largest saturation error of the guess against the step's solution over `stations`.
    fn guess_error(&self, stations: std::ops::Range<usize>) -> f64 {
        stations
            .map(|i| (self.guess[2 * i + 1] - self.swept[2 * i + 1]).abs())
            .fold(0.0f64, f64::max)
    }

    /// The two solutions agree to Newton's tolerances: 1e-9 in saturation and of the largest
    /// pressure.
    fn assert_same_solution(&self, name: &str) {
        let p_max = self
            .plain
            .iter()
            .step_by(2)
            .fold(0.0f64, |a, v| a.max(v.abs()));
        for (k, (a, b)) in self.swept.iter().zip(&self.plain).enumerate() {
            let scale = if k % 2 == 0 { p_max } else { 1.0 };
            assert!(
                (a - b).abs() <= 1e-9 * scale,
                "{name}, unknown {k}: {a} vs {b}"
            );
        }
    }
}

/// The transport sweep ([`ColumnSystem::transport_guess`]) on the column: a second step of
/// dt = 0.05 s (the front crosses about five of the 24 cells) from the converged first step,
/// whose total fluxes are the injection rate on every cell to Newton's tolerances. With the
/// Newtonian cement the fractional flow depends on the upwind saturation alone, so the
/// sweep's saturations are the step's solution: Newton from them changes no saturation by
/// more than 1e-9 (the first step's balance defect within Newton's tolerance carries over;
/// measured: none, the updates fall below the saturations' ulp) and takes two iterations
/// (one for the pressures, one that confirms). With the shear-thinning cement the sweep
/// holds |∇p| at the start state's, so the guess is only near the solution (measured
/// 5e-3–5e-2 off in saturation): Newton from it reaches the solution of Newton from the start
/// state to the tolerances (1e-9 in saturation, 1e-9 of the largest pressure), in fewer
/// iterations (measured 4–6 instead of 8–14).
#[test]
fn transport_sweep_guess_is_the_newtonian_step_and_near_the_carreau_one() {
    for (m, model) in models().into_iter().enumerate() {
        let newtonian = model.is_none();
        let step = SweptStep::of(&problem(model));
        let name = format!("model {m}");
        let guess_error = step.guess_error(0..CELLS + 1);
        eprintln!(
            "{name}: sweep moved s by up to {:.3}, its error {guess_error:.1e}; Newton {} iterations from the start state, {} from the sweep",
            step.moved(),
            step.plain_iterations,
            step.swept_iterations
        );
        assert!(step.moved() > 0.1, "{name}: the front moves in the step");
        if newtonian {
            assert!(guess_error <= 1e-9, "{name}: {guess_error:e}");
            assert_eq!(step.swept_iterations, 2, "{name}");
        }
        assert!(
            step.swept_iterations < step.plain_iterations,
            "{name}: {} vs {}",
            step.swept_iterations,
            step.plain_iterations
        );
        step.assert_same_solution(&name);
    }
}

/// Whole Buckley–Leverett runs of the 1D column (200 cells, CFL 2: 60 steps, none rejected
/// either way) with and without the transport sweep: the same steps, the final saturations
/// within 1e-9 (each step solved to a scaled update of 1e-11 from different guesses;
/// measured 7e-15), and
/// two Newton iterations per step with the sweep (Newtonian fluids: the guess's saturations
/// are each step's), where without it Newton carries the front one box per iteration (531
/// iterations measured).
#[test]
fn buckley_leverett_runs_with_the_transport_sweep_agree_in_two_iterations_per_step() {
    let with = solve_scheme_with(200, 2.0, ColumnScheme::OneDimensional, true).unwrap();
    let without = solve_scheme_with(200, 2.0, ColumnScheme::OneDimensional, false).unwrap();
    eprintln!(
        "sweep: {} steps, {} Newton iterations, {:.3} s; none: {} steps, {} iterations, {:.3} s",
        with.steps,
        with.newton_iterations,
        with.wall_seconds,
        without.steps,
        without.newton_iterations,
        without.wall_seconds
    );
    assert_eq!((with.steps, with.rejected_steps), (60, 0));
    assert_eq!((without.steps, without.rejected_steps), (60, 0));
    assert_eq!(with.newton_iterations, 2 * with.steps as u64);
    // Without the sweep Newton carries the front about one box per iteration, and at CFL 2
    // the front crosses two boxes a step: more than three iterations a step (531 measured).
    assert!(without.newton_iterations > 3 * without.steps as u64);
    let diff = with
        .cement_saturation
        .iter()
        .zip(&without.cement_saturation)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!("max |Δs_C| = {diff:.1e}");
    assert!(diff <= 1e-9, "max |Δs_C| = {diff:e}");
}

/// The sweep's other paths, on the Newtonian test column, second step of dt = 0.05 s from the
/// converged first one, against Newton from the start state:
/// - reversed flow (pressure 0 at `x_min`, 2 MPa at `x_max`, cement entering at `x_max`): the
///   stations in the order of Kahn's algorithm, not the forward one. Pressure-driven, the
///   total flux changes with the saturations, so the guess is near the solution, not on it;
/// - injection into a station with a free saturation (`x_min`: the injection alone) and an
///   outlet with its pressure alone fixed (its saturation keeps the guess): the interior
///   stations' guess is the step's solution (the total flux is the injection rate), the
///   outlet's is not.
///
/// Either way Newton from the sweep's guess reaches the solution of Newton from the start
/// state to the tolerances (1e-9 in saturation and of the largest pressure) in no more
/// iterations.
#[test]
fn transport_sweep_reversed_flow_free_inlet_and_pressure_outlet() {
    let bc = |tag: &str, field, v: f64| BoundaryCondition::Dirichlet {
        tag: tag.into(),
        field,
        value: FieldValue::Constant(v),
    };
    let mut reversed = problem(None);
    reversed.boundary = vec![
        bc("x_min", Field::Pressure, 0.0),
        bc("x_min", Field::Saturation, 1.0),
        bc("x_max", Field::Pressure, 2e6),
        bc("x_max", Field::Saturation, 0.0),
    ];
    reversed.initial.pressure =
        FieldValue::Function(Arc::new(|x: [f64; 3], _t: f64| 2e6 * x[0] / LENGTH_M));
    let mut open_ends = problem(None);
    open_ends.boundary = vec![
        BoundaryCondition::Injection {
            tag: "x_min".into(),
            rate_m3_per_s: 1e-7,
        },
        bc("x_max", Field::Pressure, 0.0),
    ];
    for (name, problem, interior_exact) in [
        ("reversed", reversed, false),
        ("open ends", open_ends, true),
    ] {
        let step = SweptStep::of(&problem);
        eprintln!(
            "{name}: sweep moved s by up to {:.3}; its error {:.1e} inside, {:.1e} at the outlet; Newton {} iterations from the start state, {} from the sweep",
            step.moved(),
            step.guess_error(0..CELLS),
            step.guess_error(CELLS..CELLS + 1),
            step.plain_iterations,
            step.swept_iterations
        );
        assert!(step.moved() > 0.05, "{name}: the front moves in the step");
        if interior_exact {
            assert!(step.guess_error(0..CELLS) <= 1e-9, "{name}");
        }
        assert!(step.swept_iterations <= step.plain_iterations, "{name}");
        step.assert_same_solution(name);
    }
}
