"""NGSolve reference: steady single-phase Darcy pressure, Galerkin Q1, cell-wise permeability.

    python ngsolve_darcy.py PARAMS.json OUT.json

PARAMS (written by vertebrox): `meshes` (VTU files next to PARAMS, coarse to fine, cell data
`permeability_m2`), `mu_pa_s`, `p_in_pa` (on x_min), `p_out_pa` (on x_max); the other faces
are impermeable, there is no volume source. Solves
    find p ∈ Q1, p = p_in on x_min, p = p_out on x_max:  ∫ (K/μ) ∇p·∇q dx = 0  ∀ q,
with K piecewise constant per cell (L2 order-0 GridFunction, one value per VTU cell), direct
solver sparsecholesky. Writes nodal pressures per level.
"""

import json
import os
import sys
import time

import ngsolve as ngs

import vtu_to_ngsolve


def solve(mesh_path, prm):
    points, hexes, cd = vtu_to_ngsolve.read_vtu(mesh_path)
    mesh = vtu_to_ngsolve.build(points, hexes)
    t0 = time.perf_counter()  # discretization, assembly and solve (not the Python mesh build)
    fes = ngs.H1(mesh, order=1, dirichlet="x_min|x_max")
    p, q = fes.TnT()
    k = ngs.GridFunction(ngs.L2(mesh, order=0))
    k.vec.FV().NumPy()[:] = cd["permeability_m2"]
    a = ngs.BilinearForm(fes, symmetric=True)
    a += (k / prm["mu_pa_s"]) * ngs.grad(p) * ngs.grad(q) * ngs.dx(bonus_intorder=2)
    a.Assemble()
    gp = ngs.GridFunction(fes)
    gp.Set(mesh.BoundaryCF({"x_min": prm["p_in_pa"], "x_max": prm["p_out_pa"]}, default=0.0), ngs.BND)
    r = -a.mat * gp.vec
    gp.vec.data += a.mat.Inverse(fes.FreeDofs(), inverse="sparsecholesky") * r
    wall = time.perf_counter() - t0
    return {
        "mesh": os.path.basename(mesh_path),
        "dofs": int(fes.ndof),
        "wall_seconds": wall,
        "pressure_pa": [float(v) for v in gp.vec.FV().NumPy()],
    }


def main(params_path, out_path):
    prm = json.load(open(params_path))
    base = os.path.dirname(os.path.abspath(params_path))
    levels = [solve(os.path.join(base, m), prm) for m in prm["meshes"]]
    out = {
        "code": "NGSolve",
        "ngsolve_version": ngs.__version__,
        "elements": "H1 order 1 (trilinear Q1) on hexahedra, Galerkin",
        "linear_solver": "sparsecholesky",
        "wall_seconds": sum(l["wall_seconds"] for l in levels),
        "levels": levels,
    }
    with open(out_path, "w") as fh:
        json.dump(out, fh)


if __name__ == "__main__":
    main(*sys.argv[1:3])
