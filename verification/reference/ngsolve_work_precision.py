"""NGSolve work against error: Q1 elasticity and Q1 Darcy on uniform hexahedral unit cubes.

    python ngsolve_work_precision.py PARAMS.json OUT.json

PARAMS: {"case": "elasticity" | "darcy", "levels": [n, ...] (cells per direction),
         "rel_tol": CG tolerance, "max_iterations": CG limit,
         "cholesky_max_dofs": largest ndof solved also by sparsecholesky}.

Both problems use H1(order=1) = trilinear Q1 on the n³ hexahedra of
`ngsolve.meshes.MakeStructured3DMesh(hexes=True)` (the same vertices and cells as
vertebrox's `structured_box`), Dirichlet conditions on the whole boundary.

- elasticity: μ = λ = 1, exact u = (0.01, 0.02, 0.03) sin πx sin πy sin πz (u = 0 on ∂Ω),
  body force f = −div σ(u), σ = 2 μ ε(u) + λ div u I, differentiated symbolically by NGSolve
  (CoefficientFunction.Diff), not by hand.
- darcy: −div(K ∇p) = f, K = 1 + 0.5 sin 2πx, exact p = sin πx sin πy sin πz, f = −div(K ∇p)
  likewise by Diff, p = exact on ∂Ω (Set on the boundary).

Solvers: CG (ngsolve.krylovspace.CGSolver; its stopping test is relative to the initial
preconditioned residual norm sqrt(r·M⁻¹r)) with point Jacobi (a.mat.CreateSmoother on the free
dofs) and, up to `cholesky_max_dofs`, sparsecholesky. One thread: ngsolve.TaskManager is NOT
used (and OMP/OpenBLAS threads are set to 1 by the caller). Timings (time.perf_counter):
`assembly_seconds` = space, forms, assembly and boundary values; `seconds` of each solver =
the solve alone (for sparsecholesky: factorization and solve). L2 errors
sqrt(∫ |u_h − u|² dx) with integration order 7 (4 Gauss points per direction).
"""

import json
import math
import sys
import time

import ngsolve as ngs
from ngsolve.krylovspace import CGSolver
from ngsolve.meshes import MakeStructured3DMesh

PI = math.pi
BND = "left|right|front|back|bottom|top"


def sines():
    return ngs.sin(PI * ngs.x) * ngs.sin(PI * ngs.y) * ngs.sin(PI * ngs.z)


def grad_cf(c):
    return [c.Diff(ngs.x), c.Diff(ngs.y), c.Diff(ngs.z)]


def elasticity(mesh):
    mu, lam = 1.0, 1.0
    s = sines()
    uex = [a * s for a in (0.01, 0.02, 0.03)]
    g = [grad_cf(c) for c in uex]  # g[i][j] = ∂u_i/∂x_j
    div = g[0][0] + g[1][1] + g[2][2]
    sigma = [[mu * (g[i][j] + g[j][i]) + (lam * div if i == j else 0) for j in range(3)] for i in range(3)]
    xs = (ngs.x, ngs.y, ngs.z)
    f = ngs.CoefficientFunction(tuple(-sum(sigma[i][j].Diff(xs[j]) for j in range(3)) for i in range(3)))
    t0 = time.perf_counter()
    fes = ngs.VectorH1(mesh, order=1, dirichlet=BND)
    u, v = fes.TnT()
    eps = lambda w: ngs.Sym(ngs.Grad(w))
    a = ngs.BilinearForm(fes, symmetric=False)
    a += (2 * mu * ngs.InnerProduct(eps(u), eps(v)) + lam * ngs.div(u) * ngs.div(v)) * ngs.dx
    rhs = ngs.LinearForm(fes)
    rhs += f * v * ngs.dx(bonus_intorder=2)
    a.Assemble()
    rhs.Assemble()
    gf = ngs.GridFunction(fes)  # u = 0 on the boundary
    assembly = time.perf_counter() - t0
    return fes, a, rhs, gf, ngs.CoefficientFunction(tuple(uex)), assembly


def darcy(mesh):
    k = 1.0 + 0.5 * ngs.sin(2 * PI * ngs.x)
    pex = sines()
    gp = grad_cf(pex)
    xs = (ngs.x, ngs.y, ngs.z)
    f = -sum((k * gp[j]).Diff(xs[j]) for j in range(3))
    t0 = time.perf_counter()
    fes = ngs.H1(mesh, order=1, dirichlet=BND)
    p, q = fes.TnT()
    a = ngs.BilinearForm(fes, symmetric=False)
    a += k * ngs.grad(p) * ngs.grad(q) * ngs.dx(bonus_intorder=2)
    rhs = ngs.LinearForm(fes)
    rhs += f * q * ngs.dx(bonus_intorder=2)
    a.Assemble()
    rhs.Assemble()
    gf = ngs.GridFunction(fes)
    gf.Set(pex, ngs.BND)
    rhs.vec.data -= a.mat * gf.vec  # lift the boundary values
    assembly = time.perf_counter() - t0
    return fes, a, rhs, gf, pex, assembly


def l2_error(gf, exact, mesh):
    d = gf - exact
    return math.sqrt(abs(ngs.Integrate(ngs.InnerProduct(d, d), mesh, order=7)))


def level(case, n, prm):
    mesh = MakeStructured3DMesh(hexes=True, nx=n, ny=n, nz=n)
    fes, a, rhs, gf, exact, assembly = (elasticity if case == "elasticity" else darcy)(mesh)
    lift = gf.vec.CreateVector()
    lift.data = gf.vec
    out = {"n": n, "dofs": int(fes.ndof), "free_dofs": int(sum(fes.FreeDofs())), "assembly_seconds": assembly}
    t0 = time.perf_counter()
    pre = a.mat.CreateSmoother(fes.FreeDofs())
    cg = CGSolver(a.mat, pre, tol=prm["rel_tol"], maxiter=prm["max_iterations"], printrates=False)
    gf.vec.data = lift + cg * rhs.vec
    t_cg = time.perf_counter() - t0
    if cg.iterations >= prm["max_iterations"]:
        raise RuntimeError(f"NGSolve CG did not converge in {cg.iterations} iterations at n = {n}")
    out["cg"] = {"preconditioner": "Jacobi (CreateSmoother)", "seconds": t_cg, "iterations": int(cg.iterations),
                 "l2_error": l2_error(gf, exact, mesh)}
    out["cholesky"] = None
    if fes.ndof <= prm["cholesky_max_dofs"]:
        t0 = time.perf_counter()
        inv = a.mat.Inverse(fes.FreeDofs(), inverse="sparsecholesky")
        gf.vec.data = lift + inv * rhs.vec
        t_ch = time.perf_counter() - t0
        out["cholesky"] = {"seconds": t_ch, "l2_error": l2_error(gf, exact, mesh)}
    return out


def main(params_path, out_path):
    prm = json.load(open(params_path))
    case = prm["case"]
    if case not in ("elasticity", "darcy"):
        raise ValueError(f"case {case!r}: expected 'elasticity' or 'darcy'")
    levels = [level(case, int(n), prm) for n in prm["levels"]]
    out = {"code": "NGSolve", "ngsolve_version": ngs.__version__, "threads": 1, "case": case,
           "elements": "H1 order 1 (trilinear Q1) on hexahedra", "rel_tol": prm["rel_tol"], "levels": levels}
    with open(out_path, "w") as fh:
        json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main(*sys.argv[1:3])
