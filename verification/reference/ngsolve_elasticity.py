"""NGSolve reference: linear elasticity on a hexahedral mesh exported by vertebrox.

    python ngsolve_elasticity.py MESH.vtu PARAMS.json OUT.json

Problem (the same discrete problem vertebrox solves, so nodal displacements must agree to
round-off of the direct solvers): Q1 = H1(order=1) on the hexahedra,
    find u with u = 0 on x_min and, for all v with v = 0 on x_min,
    ∫ (2 μ ε(u):ε(v) + λ div u div v) dx = ∫ f·v dx + ∫_{x_max} t·v ds,
with cell-wise Lamé parameters (VTU cell data `mu_pa`, `lambda_pa`), the polynomial body force
    f = (b0 y z, b1 x², b2 (x + y z))   [N/m³]
and the constant traction t on x_max (PARAMS: `body_force_coefficients`, `traction_pa`).
All integrands are polynomials of degree ≤ 3 per direction on the (affine) box cells, so the
2x2x2 Gauss rule of vertebrox and NGSolve's rule (bonus_intorder=3) both integrate them exactly.
Direct solver: sparsecholesky.
"""

import json
import sys
import time

import numpy as np
import ngsolve as ngs

import vtu_to_ngsolve


def main(mesh_path, params_path, out_path):
    prm = json.load(open(params_path))
    points, hexes, cd = vtu_to_ngsolve.read_vtu(mesh_path)
    mesh = vtu_to_ngsolve.build(points, hexes)
    t0 = time.perf_counter()  # discretization, assembly and solve (not the Python mesh build)
    fes = ngs.VectorH1(mesh, order=1, dirichlet="x_min")
    u, v = fes.TnT()
    q0 = ngs.L2(mesh, order=0)
    mu, lam = ngs.GridFunction(q0), ngs.GridFunction(q0)
    # L2 order 0: one dof per element, elements in VTU cell order.
    mu.vec.FV().NumPy()[:] = cd["mu_pa"]
    lam.vec.FV().NumPy()[:] = cd["lambda_pa"]
    eps = lambda w: ngs.Sym(ngs.Grad(w))
    a = ngs.BilinearForm(fes, symmetric=True)
    a += (2 * mu * ngs.InnerProduct(eps(u), eps(v)) + lam * ngs.div(u) * ngs.div(v)) * ngs.dx(bonus_intorder=3)
    b0, b1, b2 = prm["body_force_coefficients"]
    f = ngs.CoefficientFunction((b0 * ngs.y * ngs.z, b1 * ngs.x * ngs.x, b2 * (ngs.x + ngs.y * ngs.z)))
    t = ngs.CoefficientFunction(tuple(prm["traction_pa"]))
    rhs = ngs.LinearForm(fes)
    rhs += f * v * ngs.dx(bonus_intorder=3)
    rhs += t * v * ngs.ds("x_max", bonus_intorder=3)
    a.Assemble()
    rhs.Assemble()
    gu = ngs.GridFunction(fes)
    gu.vec.data = a.mat.Inverse(fes.FreeDofs(), inverse="sparsecholesky") * rhs.vec
    wall = time.perf_counter() - t0
    n = len(points)
    vals = gu.vec.FV().NumPy()
    # VectorH1: component-blocked dofs [ux(0..n), uy(0..n), uz(0..n)].
    disp = [[float(vals[k * n + i]) for k in range(3)] for i in range(n)]
    out = {
        "code": "NGSolve",
        "ngsolve_version": ngs.__version__,
        "elements": "H1 order 1 (trilinear Q1) on hexahedra",
        "linear_solver": "sparsecholesky",
        "dofs": int(fes.ndof),
        "wall_seconds": wall,
        "displacement_m": disp,
    }
    with open(out_path, "w") as fh:
        json.dump(out, fh)


if __name__ == "__main__":
    main(*sys.argv[1:4])
