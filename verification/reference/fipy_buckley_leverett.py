"""FiPy reference: 1D Buckley-Leverett (cement displacing marrow), cell-centred upwind finite
volumes, implicit Euler with Newton-linearised sweeps.

    python fipy_buckley_leverett.py PARAMS.json OUT.json

    φ ∂S/∂t + ∂x (v_t f(S)) = 0 on [0, L],  S(x, 0) = 0,  S(0, t) = 1,  free outflow at x = L,
    f = λ_C/(λ_C + λ_M),  λ_C = S² [1 − (1−S)^((2+ℓ)/ℓ)] / μ_C,  λ_M = (1−S)^((2+3ℓ)/ℓ) / μ_M.

Conservative upwind flux F_k = v_t f(S_up(k)) on every face k (upwind = left cell; on the
inflow face the boundary value S = 1), linearised about the previous sweep S*, which makes the
sweeps Newton iterations:  F ≈ v_t f'(S*_up) S_up + v_t [f(S*_up) − f'(S*_up) S*_up].
The first part is a FiPy UpwindConvectionTerm with face velocity v_t f'(S*_up), the second an
explicit divergence of a face flux. Sweeps repeat until max |ΔS| < sweep_tol. Inflow: S = 1 on
the left face. Outflow at x = L: FiPy convection terms are no-flux on exterior faces, so the
outflow face's share is added explicitly: an ImplicitSourceTerm with coefficient
div(mask_right · velocity) (FiPy's documented outflow recipe) and the right face's part of the
explicit flux. Linear solver: FiPy's scipy LinearLUSolver with tolerance 1e-14 relative to the initial residual
(criterion "initial"): with FiPy's default criterion (1e-5 relative to the right-hand side) the
solver returns without a solve once the sweep is nearly converged, so the sweeps "converge" at
a level of ~1e-5 in S. PARAMS: lambda_bc, mu_cement_pa_s, mu_marrow_pa_s, porosity,
total_velocity_m_per_s, length_m, t_end_s, cfl, levels (cell counts), sweep_tol, max_sweeps.
dt = cfl · h / front_speed (front_speed given in PARAMS). Writes cell saturations at t_end,
sweep counts, cement-mass balance and wall times per level.
"""

import json
import sys
import time

import numpy as np
import fipy
from fipy import CellVariable, FaceVariable, Grid1D, TransientTerm, UpwindConvectionTerm, ImplicitSourceTerm
from fipy.solvers.scipy import LinearLUSolver


def fractional_flow(s, prm):
    l = prm["lambda_bc"]
    s = np.clip(s, 0.0, 1.0)
    kc = s ** 2 * (1.0 - (1.0 - s) ** ((2.0 + l) / l))
    km = (1.0 - s) ** ((2.0 + 3.0 * l) / l)
    lc, lm = kc / prm["mu_cement_pa_s"], km / prm["mu_marrow_pa_s"]
    return lc / (lc + lm)


def fractional_flow_derivative(s, prm):
    """f'(s) by central differences of step 1e-6 at s clipped to [1e-6, 1 − 1e-6].

    Only the Newton linearisation uses it: the converged flux is v_t f(S_up) whatever f' is.
    """
    d = 1e-6
    c = np.clip(s, d, 1.0 - d)
    return (fractional_flow(c + d, prm) - fractional_flow(c - d, prm)) / (2.0 * d)


def solve(n, prm):
    length, phi, vt = prm["length_m"], prm["porosity"], prm["total_velocity_m_per_s"]
    h = length / n
    mesh = Grid1D(nx=n, dx=h)
    S = CellVariable(mesh=mesh, name="S", value=0.0, hasOld=True)
    S.constrain(1.0, mesh.facesLeft)
    vel = FaceVariable(mesh=mesh, rank=1, value=0.0)  # v_t f'(S*_up), all faces
    right = FaceVariable(mesh=mesh, rank=1, value=0.0)  # the same on the outflow face only
    rest = FaceVariable(mesh=mesh, rank=1, value=0.0)  # v_t (f − f' S*)(S*_up), all faces
    solver = LinearLUSolver(tolerance=1e-14, criterion="initial", iterations=10)
    dt = prm["cfl"] * h / prm["front_speed_m_per_s"]
    t_end = prm["t_end_s"]
    steps = int(np.ceil(t_end / dt - 1e-9))
    dt = t_end / steps
    sweeps_total, sweeps_max = 0, 0
    right_mask = np.zeros(n + 1)
    right_mask[-1] = 1.0
    # The terms refer to `vel` and `right`, whose values are updated in place each sweep.
    eq = (TransientTerm(coeff=phi) + UpwindConvectionTerm(coeff=vel)
          + ImplicitSourceTerm(coeff=right.divergence) + rest.divergence)
    t0 = time.perf_counter()
    for _ in range(steps):
        S.updateOld()
        for sweep in range(1, prm["max_sweeps"] + 1):
            s = np.array(S.value)
            # Face k (k = 0..n) lies between cells k-1 and k; flow is in +x, so the upwind
            # value is cell k-1, and the inflow value 1 on face 0.
            s_up = np.concatenate(([1.0], s))
            df = fractional_flow_derivative(s_up, prm)
            face_v = vt * df
            vel.setValue(face_v[np.newaxis, :])
            right.setValue((face_v * right_mask)[np.newaxis, :])
            rest.setValue((vt * (fractional_flow(s_up, prm) - df * s_up))[np.newaxis, :])
            eq.solve(var=S, dt=dt, solver=solver)
            change = float(np.max(np.abs(np.array(S.value) - s)))
            if change < prm["sweep_tol"]:
                break
        else:
            raise RuntimeError(f"n = {n}: sweeps did not converge (last change {change:e})")
        sweeps_total += sweep
        sweeps_max = max(sweeps_max, sweep)
    wall = time.perf_counter() - t0
    s = np.array(S.value)
    # Cement volume balance: φ ∫ S dx = v_t t − ∫ outflow dt (no outflow before breakthrough).
    mass = phi * float(np.sum(s) * h)
    return {
        "cells": n,
        "h_m": h,
        "dt_s": dt,
        "steps": steps,
        "sweeps_total": sweeps_total,
        "sweeps_max": sweeps_max,
        "wall_seconds": wall,
        "cement_volume_per_area_m": mass,
        "injected_volume_per_area_m": vt * t_end,
        "saturation": [float(v) for v in s],
    }


def main(params_path, out_path):
    prm = json.load(open(params_path))
    levels = [solve(n, prm) for n in prm["levels"]]
    out = {
        "code": "FiPy",
        "fipy_version": fipy.__version__,
        "scheme": "cell-centred FV, UpwindConvectionTerm, Newton-linearised sweeps, implicit Euler",
        "linear_solver": "fipy.solvers.scipy.LinearLUSolver",
        "wall_seconds": sum(l["wall_seconds"] for l in levels),
        "levels": levels,
    }
    with open(out_path, "w") as fh:
        json.dump(out, fh)


if __name__ == "__main__":
    main(*sys.argv[1:3])
