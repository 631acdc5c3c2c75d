"""FiPy reference: steady 1D Darcy pressure with variable permeability, cell-centred FV.

    python fipy_darcy.py PARAMS.json OUT.json

    d/dx ((K(x)/μ) dp/dx) = 0 on [0, L],  p(0) = p_in,  p(L) = p_out,
    K(x) = K0 / (1 + a sin(2πx/L)).

FiPy DiffusionTerm with the face coefficient K(x_face)/μ evaluated exactly at the face
centres, p constrained on the left and right faces; LinearLUSolver with tolerance 1e-14
relative to the initial residual. PARAMS: k0_m2, amplitude, mu_pa_s, p_in_pa, p_out_pa,
length_m, levels (cell counts). Writes cell-centre pressures and wall times per level.
"""

import json
import sys
import time

import numpy as np
import fipy
from fipy import CellVariable, DiffusionTerm, FaceVariable, Grid1D
from fipy.solvers.scipy import LinearLUSolver


def solve(n, prm):
    length = prm["length_m"]
    t0 = time.perf_counter()
    mesh = Grid1D(nx=n, dx=length / n)
    xf = np.array(mesh.faceCenters[0])
    k = prm["k0_m2"] / (1.0 + prm["amplitude"] * np.sin(2.0 * np.pi * xf / length))
    coeff = FaceVariable(mesh=mesh, value=k / prm["mu_pa_s"])
    p = CellVariable(mesh=mesh, value=0.0)
    p.constrain(prm["p_in_pa"], mesh.facesLeft)
    p.constrain(prm["p_out_pa"], mesh.facesRight)
    DiffusionTerm(coeff=coeff).solve(
        var=p, solver=LinearLUSolver(tolerance=1e-14, criterion="initial", iterations=10))
    wall = time.perf_counter() - t0
    return {"cells": n, "wall_seconds": wall, "pressure_pa": [float(v) for v in p.value]}


def main(params_path, out_path):
    prm = json.load(open(params_path))
    levels = [solve(n, prm) for n in prm["levels"]]
    out = {
        "code": "FiPy",
        "fipy_version": fipy.__version__,
        "scheme": "cell-centred FV, DiffusionTerm with exact face permeability",
        "linear_solver": "fipy.solvers.scipy.LinearLUSolver",
        "wall_seconds": sum(l["wall_seconds"] for l in levels),
        "levels": levels,
    }
    with open(out_path, "w") as fh:
        json.dump(out, fh)


if __name__ == "__main__":
    main(*sys.argv[1:3])
