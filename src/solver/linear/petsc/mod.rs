//! The PETSc backend (cargo feature `petsc`): Newton's scaled system D_r J D_x as a PETSc
//! sequential AIJ matrix, solved by a PETSc KSP whose method and preconditioner the scenario
//! key `linear.petsc_options` sets through PETSc's options database (`-ksp_type …
//! -pc_type …`, as on a PETSc command line), so that a user tunes the solve without
//! recompiling.
//!
//! Defaults (what applies where `linear.petsc_options` says nothing): flexible GMRES
//! restarted every [`super::EXTENDED_KRYLOV_RESTART`] iterations, at most
//! [`super::EXTENDED_KRYLOV_ITERATIONS`], right-preconditioned by PETSc's ILU(0). The relative
//! tolerance of every solve is Newton's (`newton.krylov_rel_tol`, or the inexact-Newton
//! forcing term where it is larger), whatever `-ksp_rtol` says, and it is checked on the true
//! residual (a KSP may report convergence on a breakdown). A solve that does not
//! converge falls back to the monolithic sparse LU within `newton.direct_max_unknowns`, as
//! every preconditioned strategy does, and is a Newton failure above it.
//!
//! PETSc is initialised once per process, on the first use, with its error handler replaced
//! by one that returns the code instead of printing a traceback; every call goes through one
//! lock (PETSc is not thread-safe), and every failing call becomes an [`Error`] naming the
//! PETSc function and its code: never a panic or an abort. Options PETSc did not read
//! (misspelt or of another object) and option values it rejects are input errors naming
//! `linear.petsc_options` (exit code 2).

mod ffi;

use super::{
    Jacobian, LinearSolveInfo, LinearSolver, LinearSolverParams, MonolithicLu, SolveRequest,
    EXACT_SOLVE_RESIDUAL, EXTENDED_KRYLOV_ITERATIONS, EXTENDED_KRYLOV_RESTART,
};
use crate::error::{Error, Result};
use crate::solver::csc_matrix::CscMatrix;
use crate::solver::vector::{axpy, norm2};
use ffi::*;
use std::ffi::{CStr, CString};
use std::ptr::null_mut;
use std::sync::{Mutex, MutexGuard};

/// The scenario key the options come from (named in errors).
pub const OPTIONS_KEY: &str = "linear.petsc_options";

/// Whether PETSc has been initialised in this process (`Some(Err)`: it failed, with why).
static PETSC: Mutex<Option<std::result::Result<(), String>>> = Mutex::new(None);

/// The PETSc lock, initialising PETSc on the first call.
fn petsc() -> Result<MutexGuard<'static, Option<std::result::Result<(), String>>>> {
    let mut guard = PETSC.lock().unwrap_or_else(|p| p.into_inner());
    if guard.is_none() {
        // SAFETY: plain C calls on process-global state, under the lock. PETSc keeps the
        // argument vector, so it is leaked: it lives as long as the process.
        let init = unsafe {
            // Calls come from whichever thread holds the lock, one at a time.
            std::ptr::addr_of_mut!(PETSC_MPI_THREAD_REQUIRED).write(MPI_THREAD_SERIALIZED);
            // No PETSc signal handlers: they would replace Rust's (SIGPIPE ignored, stack
            // overflow reported) and turn a signal into an abort of the process.
            let args: &'static mut [*mut std::os::raw::c_char] = Box::leak(Box::new([
                CString::new("vertebrox").unwrap_or_default().into_raw(),
                CString::new("-no_signal_handler")
                    .unwrap_or_default()
                    .into_raw(),
                null_mut(),
            ]));
            let mut argc: std::os::raw::c_int = 2;
            let mut argv = args.as_mut_ptr();
            let code = PetscInitialize(&mut argc, &mut argv, std::ptr::null(), std::ptr::null());
            if code != 0 {
                Err(format!("PetscInitialize failed with code {code}"))
            } else {
                let code = PetscPushErrorHandler(PetscReturnErrorHandler, null_mut());
                if code != 0 {
                    Err(format!("PetscPushErrorHandler failed with code {code}"))
                } else {
                    Ok(())
                }
            }
        };
        *guard = Some(init);
    }
    match guard.as_ref() {
        Some(Err(why)) => Err(Error::numerical("PETSc", why.clone())),
        _ => Ok(guard),
    }
}

/// PETSc's text for an error code.
fn message(code: PetscErrorCode) -> String {
    let mut text: *const std::os::raw::c_char = std::ptr::null();
    let mut specific: *mut std::os::raw::c_char = null_mut();
    // SAFETY: PetscErrorMessage writes pointers to PETSc's own NUL-terminated strings (or
    // leaves them null).
    let ok = unsafe { PetscErrorMessage(code, &mut text, &mut specific) } == 0;
    let read = |p: *const std::os::raw::c_char| {
        (!p.is_null()).then(|| {
            // SAFETY: see above.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        })
    };
    match (ok, read(text), read(specific)) {
        (true, Some(t), Some(sp)) if !sp.trim().is_empty() => format!("{t}: {}", sp.trim()),
        (true, Some(t), _) => t,
        _ => "no message".into(),
    }
}

/// An error unless `code` is 0, naming the PETSc function `func`.
fn check(code: PetscErrorCode, func: &str) -> Result<()> {
    if code == 0 {
        Ok(())
    } else {
        Err(Error::numerical(
            "PETSc",
            format!("{func} failed with PETSc error {code} ({})", message(code)),
        ))
    }
}

/// The options PETSc did not read since they were inserted, as `-name value` strings.
fn unused_options() -> Result<Vec<String>> {
    let mut n: PetscInt = 0;
    let mut names: *mut *mut std::os::raw::c_char = null_mut();
    let mut values: *mut *mut std::os::raw::c_char = null_mut();
    // SAFETY: PETSc allocates the arrays; they are read and returned to it below.
    unsafe {
        check(
            PetscOptionsLeftGet(null_mut(), &mut n, &mut names, &mut values),
            "PetscOptionsLeftGet",
        )?;
        let mut left = Vec::new();
        for i in 0..n.max(0) as usize {
            let name = CStr::from_ptr(*names.add(i)).to_string_lossy();
            let value = *values.add(i);
            left.push(if value.is_null() {
                format!("-{name}")
            } else {
                format!("-{name} {}", CStr::from_ptr(value).to_string_lossy())
            });
        }
        check(
            PetscOptionsLeftRestore(null_mut(), &mut n, &mut names, &mut values),
            "PetscOptionsLeftRestore",
        )?;
        Ok(left)
    }
}

/// A PETSc KSP on Newton's scaled Jacobian.
#[derive(Debug)]
pub struct PetscKsp {
    params: LinearSolverParams,
    /// The user's options (`linear.petsc_options`), read at the set-up.
    options: CString,
    /// For each entry of the CSR matrix PETSc holds, the position of its value in the CSC
    /// Jacobian.
    csc_position: Vec<usize>,
    n: usize,
    nnz: usize,
    mat: Mat,
    ksp: KSP,
    b: PetscVec,
    x: PetscVec,
    /// The last resort after a failed KSP solve.
    lu: MonolithicLu,
    /// KSP set-ups (one per solve on a new matrix).
    setups: usize,
}

// SAFETY: the handles are used only under the PETSc lock.
unsafe impl Send for PetscKsp {}

impl PetscKsp {
    /// The backend for Jacobians of `pattern`, under `params`, with the user's PETSc
    /// `options` (`-key value …`; empty for the defaults); `block_size` is the number of
    /// unknowns per vertex where all vertices have the same (PETSc's block methods use it).
    pub fn new(
        params: LinearSolverParams,
        options: &str,
        pattern: &CscMatrix,
        block_size: Option<usize>,
    ) -> Result<Self> {
        let options = CString::new(options).map_err(|_| {
            Error::invalid(OPTIONS_KEY, options, "PETSc options without NUL characters")
        })?;
        let user_chooses_method = options
            .to_string_lossy()
            .split_whitespace()
            .any(|o| o == "-ksp_type" || o == "-ksp_pc_side");
        let n = pattern.n;
        // PETSc's CSR copy keeps every entry in place only for rows strictly increasing in
        // each column (a repeated entry would be merged, and the value copies run past it).
        let well_formed = pattern.col_ptr.len() == n + 1
            && pattern.col_ptr[n] <= pattern.row_idx.len().min(pattern.values.len())
            && (0..n).all(|j| {
                let rows = &pattern.row_idx[pattern.col_ptr[j]..pattern.col_ptr[j + 1]];
                rows.windows(2).all(|w| w[0] < w[1]) && rows.iter().all(|&r| r < n)
            });
        if !well_formed || n == 0 {
            return Err(Error::numerical(
                "PETSc",
                "the Jacobian's pattern is empty or not a CSC matrix with strictly increasing \
                 rows in each column",
            ));
        }
        let too_large = |what: &str| {
            Error::numerical(
                "PETSc",
                format!("{what} exceeds PETSc's 32-bit indices (this PETSc build)"),
            )
        };
        let n_i = PetscInt::try_from(n).map_err(|_| too_large("the number of unknowns"))?;
        let nnz = pattern.nnz();
        PetscInt::try_from(nnz).map_err(|_| too_large("the number of matrix entries"))?;
        // CSR of the CSC pattern: columns visited in order give sorted rows.
        let mut row_ptr = vec![0 as PetscInt; n + 1];
        for &r in &pattern.row_idx[..nnz] {
            row_ptr[r + 1] += 1;
        }
        for i in 0..n {
            row_ptr[i + 1] += row_ptr[i];
        }
        let mut next: Vec<usize> = row_ptr[..n].iter().map(|&p| p as usize).collect();
        let mut col_idx = vec![0 as PetscInt; nnz];
        let mut csc_position = vec![0usize; nnz];
        let mut values = vec![0.0; nnz];
        for j in 0..n {
            for k in pattern.col_ptr[j]..pattern.col_ptr[j + 1] {
                let r = pattern.row_idx[k];
                let p = next[r];
                next[r] += 1;
                col_idx[p] = j as PetscInt;
                csc_position[p] = k;
                values[p] = pattern.values[k];
            }
        }
        let mut solver = PetscKsp {
            params,
            options,
            csc_position,
            n,
            nnz,
            mat: null_mut(),
            ksp: null_mut(),
            b: null_mut(),
            x: null_mut(),
            lu: MonolithicLu::default(),
            setups: 0,
        };
        // The solver is declared before the lock is taken, so that an error (which drops it,
        // and its Drop takes the lock) is returned after the lock is released.
        let lock = petsc()?;
        // SAFETY: C calls under the lock on handles this struct owns (destroyed in Drop).
        let created = unsafe {
            (|| -> Result<()> {
                let comm = std::ptr::addr_of!(PETSC_COMM_WORLD).read();
                check(MatCreate(comm, &mut solver.mat), "MatCreate")?;
                check(MatSetSizes(solver.mat, n_i, n_i, n_i, n_i), "MatSetSizes")?;
                check(MatSetType(solver.mat, c"seqaij".as_ptr()), "MatSetType")?;
                if let Some(bs) = block_size.filter(|&bs| bs > 1 && n % bs == 0) {
                    check(
                        MatSetBlockSize(solver.mat, bs as PetscInt),
                        "MatSetBlockSize",
                    )?;
                }
                check(
                    MatSeqAIJSetPreallocationCSR(
                        solver.mat,
                        row_ptr.as_ptr(),
                        col_idx.as_ptr(),
                        values.as_ptr(),
                    ),
                    "MatSeqAIJSetPreallocationCSR",
                )?;
                check(VecCreateSeq(comm, n_i, &mut solver.b), "VecCreateSeq")?;
                check(VecCreateSeq(comm, n_i, &mut solver.x), "VecCreateSeq")?;
                check(KSPCreate(comm, &mut solver.ksp), "KSPCreate")?;
                check(
                    KSPSetOperators(solver.ksp, solver.mat, solver.mat),
                    "KSPSetOperators",
                )?;
                check(KSPSetType(solver.ksp, c"fgmres".as_ptr()), "KSPSetType")?;
                // Right preconditioning for the default method: the residual it tests is then
                // the true one, which Newton's tolerance is about. A method the user chooses
                // keeps its own side (not every method has a right one).
                if !user_chooses_method {
                    check(KSPSetPCSide(solver.ksp, PC_RIGHT), "KSPSetPCSide")?;
                }
                check(
                    KSPGMRESSetRestart(solver.ksp, EXTENDED_KRYLOV_RESTART as PetscInt),
                    "KSPGMRESSetRestart",
                )?;
                check(
                    KSPSetTolerances(
                        solver.ksp,
                        params.krylov_rel_tol,
                        PETSC_DEFAULT as PetscReal,
                        PETSC_DEFAULT as PetscReal,
                        EXTENDED_KRYLOV_ITERATIONS as PetscInt,
                    ),
                    "KSPSetTolerances",
                )?;
                let mut pc: PC = null_mut();
                check(KSPGetPC(solver.ksp, &mut pc), "KSPGetPC")?;
                check(PCSetType(pc, c"ilu".as_ptr()), "PCSetType")?;
                // Where no cement has arrived its saturation equation has no diagonal term of its
                // own (zero mobility): a zero pivot, which a point ILU must shift.
                check(
                    PCFactorSetShiftType(pc, MAT_SHIFT_NONZERO),
                    "PCFactorSetShiftType",
                )?;
                Ok(())
            })()
        };
        drop(lock);
        created?;
        // The identity on the pattern: a system every method solves, to read and check the
        // options before the first time step.
        let identity: Vec<f64> = (0..n)
            .flat_map(|r| {
                let cols = &col_idx[row_ptr[r] as usize..row_ptr[r + 1] as usize];
                cols.iter()
                    .map(move |&c| if c as usize == r { 1.0 } else { 0.0 })
            })
            .collect();
        solver.configure(&identity)?;
        Ok(solver)
    }

    /// Read the user's options into the KSP and set it up on the matrix with CSR values
    /// `values` (right-hand side all ones): option values PETSc rejects, options it does not
    /// use and a set-up that fails are input errors naming [`OPTIONS_KEY`].
    fn configure(&mut self, values: &[f64]) -> Result<()> {
        let _lock = petsc()?;
        // SAFETY: C calls under the lock on handles this struct owns.
        unsafe {
            self.load(values.iter().copied())?;
            self.load_rhs(&vec![1.0; self.n])?;
            check(PetscOptionsClear(null_mut()), "PetscOptionsClear")?;
            check(
                PetscOptionsInsertString(null_mut(), self.options.as_ptr()),
                "PetscOptionsInsertString",
            )
            .map_err(|e| self.options_error(format!("PETSc cannot parse them: {e}")))?;
            let configured = check(KSPSetFromOptions(self.ksp), "KSPSetFromOptions")
                .map_err(|e| self.options_error(format!("PETSc rejects them: {e}")))
                .and_then(|()| {
                    // Sub-solvers (field splits, multigrid levels) read their options at the
                    // first set-up, inside the first solve.
                    check(KSPSolve(self.ksp, self.b, self.x), "KSPSolve").map_err(|e| {
                        self.options_error(format!("a first solve with them fails: {e}"))
                    })
                });
            let left = unused_options();
            check(PetscOptionsClear(null_mut()), "PetscOptionsClear")?;
            configured?;
            let left = left?;
            if !left.is_empty() {
                return Err(self.options_error(format!(
                    "PETSc did not use {} (misspelt, or for an object this solve does not have)",
                    left.join(", ")
                )));
            }
        }
        Ok(())
    }

    /// Copy `values` (in PETSc's CSR order) into the matrix. Call under the lock.
    unsafe fn load(&mut self, values: impl Iterator<Item = f64>) -> Result<()> {
        let mut a: *mut PetscScalar = null_mut();
        check(MatSeqAIJGetArray(self.mat, &mut a), "MatSeqAIJGetArray")?;
        let dst = std::slice::from_raw_parts_mut(a, self.nnz);
        for (d, v) in dst.iter_mut().zip(values) {
            *d = v;
        }
        check(
            MatSeqAIJRestoreArray(self.mat, &mut a),
            "MatSeqAIJRestoreArray",
        )?;
        // Assembly marks the matrix as changed, so that the next solve sets the
        // preconditioner up again.
        check(
            MatAssemblyBegin(self.mat, MAT_FINAL_ASSEMBLY),
            "MatAssemblyBegin",
        )?;
        check(
            MatAssemblyEnd(self.mat, MAT_FINAL_ASSEMBLY),
            "MatAssemblyEnd",
        )
    }

    /// Copy `rhs` into the right-hand side vector. Call under the lock.
    unsafe fn load_rhs(&mut self, rhs: &[f64]) -> Result<()> {
        let mut bp: *mut PetscScalar = null_mut();
        check(VecGetArray(self.b, &mut bp), "VecGetArray")?;
        std::slice::from_raw_parts_mut(bp, self.n).copy_from_slice(rhs);
        check(VecRestoreArray(self.b, &mut bp), "VecRestoreArray")
    }

    /// The KSP and PC types in use (after the first solve: as the options chose them).
    pub fn method(&self) -> Result<(String, String)> {
        let _lock = petsc()?;
        // SAFETY: the type names are static strings of PETSc's.
        unsafe {
            let mut k: *const std::os::raw::c_char = std::ptr::null();
            check(KSPGetType(self.ksp, &mut k), "KSPGetType")?;
            let mut pc: PC = null_mut();
            check(KSPGetPC(self.ksp, &mut pc), "KSPGetPC")?;
            let mut p: *const std::os::raw::c_char = std::ptr::null();
            check(PCGetType(pc, &mut p), "PCGetType")?;
            let name = |s: *const std::os::raw::c_char| {
                if s.is_null() {
                    String::new()
                } else {
                    CStr::from_ptr(s).to_string_lossy().into_owned()
                }
            };
            Ok((name(k), name(p)))
        }
    }

    /// One KSP solve of the scaled matrix in `m` with right-hand side `rhs` into `dy`:
    /// the iterations, PETSc's converged reason (> 0 converged) and the set-up time [s].
    fn ksp_solve(
        &mut self,
        m: &CscMatrix,
        rhs: &[f64],
        dy: &mut [f64],
        rel_tol: f64,
    ) -> Result<(u32, i32, f64)> {
        if m.nnz() != self.nnz || rhs.len() != self.n || dy.len() != self.n {
            return Err(Error::numerical(
                "PETSc",
                "the Jacobian or the vectors are not of the pattern the backend was set up for",
            ));
        }
        let _lock = petsc()?;
        // SAFETY: C calls under the lock; the arrays PETSc lends are of length n (the
        // vectors) and nnz (the matrix) and are returned before the next call.
        unsafe {
            let position = std::mem::take(&mut self.csc_position);
            let loaded = self.load(position.iter().map(|&k| m.values[k]));
            self.csc_position = position;
            loaded?;
            self.load_rhs(rhs)?;
            check(
                KSPSetTolerances(
                    self.ksp,
                    rel_tol,
                    PETSC_DEFAULT as PetscReal,
                    PETSC_DEFAULT as PetscReal,
                    PETSC_DEFAULT,
                ),
                "KSPSetTolerances",
            )?;
            // The set-up (the preconditioner of the new matrix) apart from the iterations.
            let clock = std::time::Instant::now();
            // The operator again: the KSP redoes what depends on the matrix, the preconditioner
            // is rebuilt (its matrix's state has changed), and so are its sub-blocks'.
            check(
                KSPSetOperators(self.ksp, self.mat, self.mat),
                "KSPSetOperators",
            )?;
            check(KSPSetUp(self.ksp), "KSPSetUp")?;
            let mut pc: PC = null_mut();
            check(KSPGetPC(self.ksp, &mut pc), "KSPGetPC")?;
            check(PCSetUp(pc), "PCSetUp")?;
            check(KSPSetUpOnBlocks(self.ksp), "KSPSetUpOnBlocks")?;
            let setup_seconds = clock.elapsed().as_secs_f64();
            check(KSPSolve(self.ksp, self.b, self.x), "KSPSolve")?;
            self.setups += 1;
            let mut reason = 0;
            check(
                KSPGetConvergedReason(self.ksp, &mut reason),
                "KSPGetConvergedReason",
            )?;
            let mut its: PetscInt = 0;
            check(
                KSPGetIterationNumber(self.ksp, &mut its),
                "KSPGetIterationNumber",
            )?;
            let mut xp: *mut PetscScalar = null_mut();
            check(VecGetArray(self.x, &mut xp), "VecGetArray")?;
            dy.copy_from_slice(std::slice::from_raw_parts(xp, self.n));
            check(VecRestoreArray(self.x, &mut xp), "VecRestoreArray")?;
            Ok((its.max(0) as u32, reason, setup_seconds))
        }
    }

    fn options_error(&self, why: String) -> Error {
        Error::invalid(
            OPTIONS_KEY,
            format!("\"{}\"", self.options.to_string_lossy()),
            format!("PETSc options for a KSP and its preconditioner; {why}"),
        )
    }
}

impl Drop for PetscKsp {
    fn drop(&mut self) {
        if let Ok(_lock) = petsc() {
            // SAFETY: destroying handles this struct created (PETSc accepts null ones).
            unsafe {
                KSPDestroy(&mut self.ksp);
                VecDestroy(&mut self.b);
                VecDestroy(&mut self.x);
                MatDestroy(&mut self.mat);
            }
        }
    }
}

impl LinearSolver for PetscKsp {
    fn name(&self) -> &'static str {
        "petsc"
    }

    fn solve(
        &mut self,
        jac: &mut Jacobian,
        request: SolveRequest<'_>,
        dy: &mut [f64],
        info: &mut LinearSolveInfo,
    ) -> Result<()> {
        let SolveRequest {
            scaling,
            rhs,
            forcing,
            ..
        } = request;
        if !jac.is_scaled() {
            jac.scale(scaling.row, scaling.var);
        }
        let rel_tol = self.params.krylov_rel_tol.max(forcing);
        let rhs_norm = norm2(rhs);
        let why = match self.ksp_solve(jac.matrix(), rhs, dy, rel_tol) {
            Ok((its, reason, setup_seconds)) => {
                info.factorizations += 1;
                info.setup_seconds += setup_seconds;
                info.krylov_iterations += its;
                // The true residual: a KSP may report convergence on a breakdown (a
                // preconditioner that annihilates the residual gives a zero update), so its own
                // estimate is not taken on trust.
                let mut r = vec![0.0; rhs.len()];
                jac.product(dy, &mut r);
                axpy(-1.0, rhs, &mut r);
                let rnorm = norm2(&r);
                let rel = rnorm / rhs_norm.max(f64::MIN_POSITIVE);
                // Ten times the tolerance: the KSP tests its own recurrence of the residual,
                // which drifts from the true one by round-off near tight tolerances.
                if reason > 0 && rnorm <= 10.0 * rel_tol * rhs_norm {
                    info.exact = rnorm <= EXACT_SOLVE_RESIDUAL * rhs_norm;
                    return Ok(());
                }
                if reason > 0 {
                    format!(
                        "reported convergence (reason {reason}) after {its} iterations, but the \
                         true relative residual is {rel:.1e} for a tolerance of {rel_tol:.1e}"
                    )
                } else {
                    format!(
                        "did not converge (reason {reason}) in {its} iterations: true relative \
                         residual {rel:.1e}, tolerance {rel_tol:.1e}"
                    )
                }
            }
            // A PETSc failure in the set-up or the iterations (memory, a zero pivot) is
            // answered like a solve that did not converge.
            Err(e) => e.to_string(),
        };
        self.params
            .direct_allowed(self.n, "the fallback after a failed PETSc solve")
            .map_err(|e| Error::numerical("PETSc KSPSolve", format!("{why}; {e}")))?;
        self.lu.solve(jac, scaling, rhs, dy, info)
    }

    fn factorizations(&self) -> usize {
        self.setups + self.lu.factorizations()
    }
}
