"""Build an NGSolve mesh from a hexahedral VTU written by vertebrox (read with meshio).

VTK_HEXAHEDRON and netgen hexahedra use the same local vertex order (bottom face 0-3
counter-clockwise seen from above, 4-7 directly above); `check_mesh` verifies it on every run:
the NGSolve volume must equal the sum of the exact (trilinear) hex volumes and every H1 order-1
dof must be the VTU point with the same index (a P1 field x interpolated by vertex values is
compared with the coordinate function at every vertex).

Boundary faces (faces of exactly one hexahedron) are labelled geometrically like vertebrox's box
tags: `x_min`, `x_max`, `y_min`, `y_max`, `z_min`, `z_max` (all four corners on the plane), so
the labels do not depend on vertebrox's own tagging.
"""

import meshio
import numpy as np
import ngsolve as ngs
from netgen.meshing import Mesh as NGMesh, MeshPoint, Element3D, Element2D, FaceDescriptor
from netgen.csg import Pnt

# Local faces of a VTK hexahedron, listed counter-clockwise seen from outside.
HEX_FACES = [(0, 4, 7, 3), (1, 2, 6, 5), (0, 1, 5, 4), (3, 7, 6, 2), (0, 3, 2, 1), (4, 5, 6, 7)]
TAGS = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"]


def read_vtu(path):
    m = meshio.read(path)
    hexes = [c.data for c in m.cells if c.type == "hexahedron"]
    if len(hexes) != 1 or len(m.cells) != 1:
        raise ValueError(f"{path}: expected one block of hexahedra, got {[c.type for c in m.cells]}")
    cell_data = {k: np.asarray(v[0]) for k, v in m.cell_data.items()}
    return np.asarray(m.points, dtype=float), np.asarray(hexes[0], dtype=int), cell_data


def build(points, hexes):
    """NGSolve mesh with one volume region `cells` and boundaries labelled by TAGS."""
    ng = NGMesh(dim=3)
    ids = [ng.Add(MeshPoint(Pnt(*map(float, p)))) for p in points]
    ng.SetMaterial(1, "cells")
    for h in hexes:
        ng.Add(Element3D(1, [ids[i] for i in h]))
    lo, hi = points.min(axis=0), points.max(axis=0)
    tol = 1e-9 * np.max(hi - lo)
    count = {}
    for h in hexes:
        for f in HEX_FACES:
            key = tuple(sorted(int(h[i]) for i in f))
            count[key] = count.get(key, 0) + 1
    for k, name in enumerate(TAGS):
        ng.Add(FaceDescriptor(surfnr=k + 1, domin=1, domout=0, bc=k + 1))
        ng.SetBCName(k, name)
    n_bnd = 0
    for h in hexes:
        for f in HEX_FACES:
            vs = [int(h[i]) for i in f]
            if count[tuple(sorted(vs))] != 1:
                continue
            xs = points[vs]
            tag = None
            for d in range(3):
                if np.all(np.abs(xs[:, d] - lo[d]) < tol):
                    tag = 2 * d
                elif np.all(np.abs(xs[:, d] - hi[d]) < tol):
                    tag = 2 * d + 1
            if tag is None:
                raise ValueError(f"boundary face {vs} is not on a bounding-box plane")
            ng.Add(Element2D(tag + 1, [ids[i] for i in vs]))
            n_bnd += 1
    mesh = ngs.Mesh(ng)
    check_mesh(mesh, points, hexes)
    return mesh


def hex_volume(x):
    """Exact volume of a trilinear hexahedron (2x2x2 Gauss integrates det J exactly)."""
    g = 1.0 / np.sqrt(3.0)
    vol = 0.0
    for a in (-g, g):
        for b in (-g, g):
            for c in (-g, g):
                xi, eta, zeta = (a + 1) / 2, (b + 1) / 2, (c + 1) / 2
                dn = np.array([
                    [-(1 - eta) * (1 - zeta), -(1 - xi) * (1 - zeta), -(1 - xi) * (1 - eta)],
                    [(1 - eta) * (1 - zeta), -xi * (1 - zeta), -xi * (1 - eta)],
                    [eta * (1 - zeta), xi * (1 - zeta), -xi * eta],
                    [-eta * (1 - zeta), (1 - xi) * (1 - zeta), -(1 - xi) * eta],
                    [-(1 - eta) * zeta, -(1 - xi) * zeta, (1 - xi) * (1 - eta)],
                    [(1 - eta) * zeta, -xi * zeta, xi * (1 - eta)],
                    [eta * zeta, xi * zeta, xi * eta],
                    [-eta * zeta, (1 - xi) * zeta, (1 - xi) * eta],
                ])
                vol += np.linalg.det(x.T @ dn) / 8.0
    return vol


def check_mesh(mesh, points, hexes):
    vol = sum(hex_volume(points[h]) for h in hexes)
    ng_vol = ngs.Integrate(ngs.CoefficientFunction(1.0), mesh, order=2)
    if abs(ng_vol - vol) > 1e-12 * vol:
        raise AssertionError(f"NGSolve volume {ng_vol} != hex volume {vol}: vertex order mismatch")
    fes = ngs.H1(mesh, order=1)
    if fes.ndof != len(points):
        raise AssertionError(f"H1 order 1 has {fes.ndof} dofs, mesh has {len(points)} points")
    for d, coord in enumerate((ngs.x, ngs.y, ngs.z)):
        gf = ngs.GridFunction(fes)
        gf.vec.FV().NumPy()[:] = points[:, d]
        err = ngs.Integrate((gf - coord) ** 2, mesh, order=4)
        if err > 1e-20 * vol:
            raise AssertionError(f"dof order differs from VTU point order (coordinate {d}: {err})")
