"""NGSolve reference: transient single-phase Biot consolidation (Terzaghi column), Q1-Q1.

    python ngsolve_biot.py MESH.vtu PARAMS.json OUT.json

Column [0, W]² × [0, H] (z up) from the VTU vertebrox wrote. Incompressible constituents,
Biot coefficient 1, no storage; implicit Euler with fixed step dt from u = 0 at t = 0:
    ∫ (2μ ε(u):ε(v) + λ div u div v − p div v) dx = −q0 ∫_{z_max} v_z ds
    ∫ (div u − div u_old)/dt w dx + ∫ (K/μ_f) ∇p·∇w dx = 0
for all test functions (v, w) vanishing where the trial functions are fixed:
u_x = 0 on x_min|x_max, u_y = 0 on y_min|y_max, u_z = 0 on z_min (rollers), p = 0 on z_max
(drained); no flux elsewhere. Displacement components and pressure are each H1 order 1
(trilinear Q1). Each step is one linear solve, by scipy's sparse LU (spsolve) on the matrix
NGSolve assembled, restricted to the free dofs (NGSolve's own sparse Cholesky needs symmetry).
PARAMS: dt_s, steps, output_steps, load_pa, mu_l_pa, lambda_l_pa, permeability_m2,
mu_fluid_pa_s. Writes nodal (u_x, u_y, u_z, p) at the output steps.
"""

import json
import sys
import time

import numpy as np
import ngsolve as ngs
import scipy
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import vtu_to_ngsolve


def main(mesh_path, params_path, out_path):
    prm = json.load(open(params_path))
    points, hexes, _ = vtu_to_ngsolve.read_vtu(mesh_path)
    mesh = vtu_to_ngsolve.build(points, hexes)
    t0 = time.perf_counter()
    ux = ngs.H1(mesh, order=1, dirichlet="x_min|x_max")
    uy = ngs.H1(mesh, order=1, dirichlet="y_min|y_max")
    uz = ngs.H1(mesh, order=1, dirichlet="z_min")
    pp = ngs.H1(mesh, order=1, dirichlet="z_max")
    X = ux * uy * uz * pp
    (ax, ay, az, p), (vx, vy, vz, w) = X.TnT()
    u = ngs.CoefficientFunction((ax, ay, az))
    v = ngs.CoefficientFunction((vx, vy, vz))
    gu = ngs.CoefficientFunction((ngs.grad(ax), ngs.grad(ay), ngs.grad(az)), dims=(3, 3))
    gv = ngs.CoefficientFunction((ngs.grad(vx), ngs.grad(vy), ngs.grad(vz)), dims=(3, 3))
    eps_u, eps_v = 0.5 * (gu + gu.trans), 0.5 * (gv + gv.trans)
    div_u = ngs.grad(ax)[0] + ngs.grad(ay)[1] + ngs.grad(az)[2]
    div_v = ngs.grad(vx)[0] + ngs.grad(vy)[1] + ngs.grad(vz)[2]
    mu, lam, dt = prm["mu_l_pa"], prm["lambda_l_pa"], prm["dt_s"]
    mob = prm["permeability_m2"] / prm["mu_fluid_pa_s"]
    a = ngs.BilinearForm(X)
    a += (2 * mu * ngs.InnerProduct(eps_u, eps_v) + lam * div_u * div_v - p * div_v) * ngs.dx(bonus_intorder=2)
    a += (div_u / dt * w + mob * ngs.grad(p) * ngs.grad(w)) * ngs.dx(bonus_intorder=2)
    a.Assemble()
    # Right-hand side: the load, and the old-divergence term div(u_old)/dt tested with w.
    load = ngs.LinearForm(X)
    load += -prm["load_pa"] * vz * ngs.ds("z_max", bonus_intorder=2)
    load.Assemble()
    old = ngs.BilinearForm(X)
    old += div_u / dt * w * ngs.dx(bonus_intorder=2)
    old.Assemble()
    free = np.array(list(X.FreeDofs()), dtype=bool)
    rows, cols, vals = a.mat.COO()
    A = sp.csr_matrix((np.array(vals), (np.array(rows), np.array(cols))), shape=(X.ndof, X.ndof))
    A_ff = sp.csc_matrix(A[free][:, free])
    lu = spla.splu(A_ff)
    r2, c2, v2 = old.mat.COO()
    B = sp.csr_matrix((np.array(v2), (np.array(r2), np.array(c2))), shape=(X.ndof, X.ndof))
    f_load = load.vec.FV().NumPy().copy()
    x = np.zeros(X.ndof)  # all Dirichlet values are zero
    n = len(points)
    outputs = []
    for step in range(1, prm["steps"] + 1):
        rhs = f_load + B @ x
        x_new = np.zeros(X.ndof)
        x_new[free] = lu.solve(rhs[free])
        x = x_new
        if step in prm["output_steps"]:
            blocks = x.reshape(4, n)  # product space: [u_x | u_y | u_z | p], one dof per vertex
            outputs.append({
                "step": step,
                "time_s": step * dt,
                "u_m": [[float(blocks[k, i]) for k in range(3)] for i in range(n)],
                "p_pa": [float(blocks[3, i]) for i in range(n)],
            })
    wall = time.perf_counter() - t0
    out = {
        "code": "NGSolve",
        "ngsolve_version": ngs.__version__,
        "scipy_version": scipy.__version__,
        "elements": "H1 order 1 (trilinear Q1) for u_x, u_y, u_z and p, implicit Euler",
        "linear_solver": "scipy.sparse.linalg.splu",
        "dofs": int(X.ndof),
        "wall_seconds": wall,
        "outputs": outputs,
    }
    with open(out_path, "w") as fh:
        json.dump(out, fh)


if __name__ == "__main__":
    main(*sys.argv[1:4])
