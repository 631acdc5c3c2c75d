//! The few PETSc 3.18 functions the backend calls, declared by hand (real double scalars,
//! 32-bit `PetscInt`, as Debian's `petsc-dev` is built). Handles are opaque pointers; error
//! codes, booleans and enums are C ints.

#![allow(
    non_camel_case_types,
    non_snake_case,
    dead_code,
    clippy::upper_case_acronyms
)]

use std::os::raw::{c_char, c_int, c_void};

pub type PetscErrorCode = c_int;
pub type PetscInt = c_int;
pub type PetscBool = c_int;
pub type PetscScalar = f64;
pub type PetscReal = f64;
/// With OpenMPI an `MPI_Comm` is a pointer.
pub type MPI_Comm = *mut c_void;

/// Opaque handles.
pub type Mat = *mut c_void;
pub type PetscVec = *mut c_void;
pub type KSP = *mut c_void;
pub type PC = *mut c_void;
pub type PetscOptions = *mut c_void;

/// `MAT_FINAL_ASSEMBLY`.
pub const MAT_FINAL_ASSEMBLY: c_int = 0;
/// `MPI_THREAD_SERIALIZED`: any thread may call, one at a time (OpenMPI's value).
pub const MPI_THREAD_SERIALIZED: c_int = 2;
/// `PC_RIGHT`: right preconditioning, whose Krylov residual is the true one.
pub const PC_RIGHT: c_int = 1;
/// `MAT_SHIFT_NONZERO`: a zero pivot of a factorization is shifted off zero.
pub const MAT_SHIFT_NONZERO: c_int = 1;
/// `MAT_SHIFT_INBLOCKS`: zero pivots shifted within the diagonal blocks.
pub const MAT_SHIFT_INBLOCKS: c_int = 3;
/// `PETSC_DEFAULT`, for tolerances left as they are.
pub const PETSC_DEFAULT: c_int = -2;

/// The signature of a PETSc error handler.
pub type ErrorHandler = unsafe extern "C" fn(
    MPI_Comm,
    c_int,
    *const c_char,
    *const c_char,
    PetscErrorCode,
    c_int,
    *const c_char,
    *mut c_void,
) -> PetscErrorCode;

// Linked by build.rs (pkg-config module PETSc).
extern "C" {
    /// Written by PetscInitialize: read it only after, through a raw pointer.
    pub static mut PETSC_COMM_WORLD: MPI_Comm;
    /// The MPI thread level PETSc asks MPI for; set before PetscInitialize.
    pub static mut PETSC_MPI_THREAD_REQUIRED: c_int;

    pub fn PetscInitialize(
        argc: *mut c_int,
        args: *mut *mut *mut c_char,
        file: *const c_char,
        help: *const c_char,
    ) -> PetscErrorCode;
    pub fn PetscPushErrorHandler(handler: ErrorHandler, ctx: *mut c_void) -> PetscErrorCode;
    pub fn PetscReturnErrorHandler(
        comm: MPI_Comm,
        line: c_int,
        func: *const c_char,
        file: *const c_char,
        n: PetscErrorCode,
        p: c_int,
        mess: *const c_char,
        ctx: *mut c_void,
    ) -> PetscErrorCode;
    pub fn PetscErrorMessage(
        code: PetscErrorCode,
        text: *mut *const c_char,
        specific: *mut *mut c_char,
    ) -> PetscErrorCode;

    pub fn PetscOptionsClear(options: PetscOptions) -> PetscErrorCode;
    pub fn PetscOptionsInsertString(options: PetscOptions, s: *const c_char) -> PetscErrorCode;
    pub fn PetscOptionsLeftGet(
        options: PetscOptions,
        n: *mut PetscInt,
        names: *mut *mut *mut c_char,
        values: *mut *mut *mut c_char,
    ) -> PetscErrorCode;
    pub fn PetscOptionsLeftRestore(
        options: PetscOptions,
        n: *mut PetscInt,
        names: *mut *mut *mut c_char,
        values: *mut *mut *mut c_char,
    ) -> PetscErrorCode;

    pub fn MatCreate(comm: MPI_Comm, mat: *mut Mat) -> PetscErrorCode;
    pub fn MatSetSizes(
        mat: Mat,
        m: PetscInt,
        n: PetscInt,
        big_m: PetscInt,
        big_n: PetscInt,
    ) -> PetscErrorCode;
    pub fn MatSetType(mat: Mat, kind: *const c_char) -> PetscErrorCode;
    pub fn MatSeqAIJSetPreallocationCSR(
        mat: Mat,
        i: *const PetscInt,
        j: *const PetscInt,
        v: *const PetscScalar,
    ) -> PetscErrorCode;
    pub fn MatSeqAIJGetArray(mat: Mat, array: *mut *mut PetscScalar) -> PetscErrorCode;
    pub fn MatSeqAIJRestoreArray(mat: Mat, array: *mut *mut PetscScalar) -> PetscErrorCode;
    pub fn MatAssemblyBegin(mat: Mat, kind: c_int) -> PetscErrorCode;
    pub fn MatAssemblyEnd(mat: Mat, kind: c_int) -> PetscErrorCode;
    pub fn MatSetBlockSize(mat: Mat, bs: PetscInt) -> PetscErrorCode;
    pub fn MatDestroy(mat: *mut Mat) -> PetscErrorCode;

    pub fn VecCreateSeq(comm: MPI_Comm, n: PetscInt, v: *mut PetscVec) -> PetscErrorCode;
    pub fn VecGetArray(v: PetscVec, array: *mut *mut PetscScalar) -> PetscErrorCode;
    pub fn VecRestoreArray(v: PetscVec, array: *mut *mut PetscScalar) -> PetscErrorCode;
    pub fn VecDestroy(v: *mut PetscVec) -> PetscErrorCode;

    pub fn KSPCreate(comm: MPI_Comm, ksp: *mut KSP) -> PetscErrorCode;
    pub fn KSPSetOperators(ksp: KSP, a: Mat, p: Mat) -> PetscErrorCode;
    pub fn KSPSetType(ksp: KSP, kind: *const c_char) -> PetscErrorCode;
    pub fn KSPGetPC(ksp: KSP, pc: *mut PC) -> PetscErrorCode;
    pub fn PCSetType(pc: PC, kind: *const c_char) -> PetscErrorCode;
    pub fn PCSetUp(pc: PC) -> PetscErrorCode;
    pub fn PCFactorSetShiftType(pc: PC, kind: c_int) -> PetscErrorCode;
    pub fn KSPSetTolerances(
        ksp: KSP,
        rtol: PetscReal,
        abstol: PetscReal,
        dtol: PetscReal,
        maxits: PetscInt,
    ) -> PetscErrorCode;
    pub fn KSPSetPCSide(ksp: KSP, side: c_int) -> PetscErrorCode;
    pub fn KSPGMRESSetRestart(ksp: KSP, restart: PetscInt) -> PetscErrorCode;
    pub fn KSPSetFromOptions(ksp: KSP) -> PetscErrorCode;
    pub fn KSPSetUp(ksp: KSP) -> PetscErrorCode;
    pub fn KSPSetUpOnBlocks(ksp: KSP) -> PetscErrorCode;
    pub fn KSPSolve(ksp: KSP, b: PetscVec, x: PetscVec) -> PetscErrorCode;
    pub fn KSPGetConvergedReason(ksp: KSP, reason: *mut c_int) -> PetscErrorCode;
    pub fn KSPGetIterationNumber(ksp: KSP, its: *mut PetscInt) -> PetscErrorCode;
    pub fn KSPGetResidualNorm(ksp: KSP, rnorm: *mut PetscReal) -> PetscErrorCode;
    pub fn KSPGetType(ksp: KSP, kind: *mut *const c_char) -> PetscErrorCode;
    pub fn PCGetType(pc: PC, kind: *mut *const c_char) -> PetscErrorCode;
    pub fn KSPDestroy(ksp: *mut KSP) -> PetscErrorCode;
}
