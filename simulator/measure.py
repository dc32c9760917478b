"""Measurements of a relaxed tissue: the per-step and per-cell rows written to Parquet.

Radial and orthoradial directions are relative to the primordium: the radial direction of
a cell is the in-plane projection of the vector from the top primordium cell's centroid to
its own centroid; the orthoradial direction is ``normal x radial``. The height h is the
paper's: the distance from the top cell's centroid to the mean of the primordium's
boundary vertices (vertices shared by a primordium cell and a non-primordium cell).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import geometry
from .tissue import PRIMORDIUM, Tissue, Topology


@dataclass
class CellGeometry:
    centroid: np.ndarray
    normal: np.ndarray
    area: np.ndarray
    perimeter: np.ndarray
    shape_eigs: np.ndarray    # (n, 2) major, minor eigenvalues of M
    axes: np.ndarray          # (n, 2, 3) major and minor unit axes
    M: np.ndarray             # (n, 3, 3) tangent tensor
    mean_curvature: np.ndarray
    gaussian_curvature: np.ndarray
    min_wall: np.ndarray
    min_fan_angle: np.ndarray


def cell_geometry(X: np.ndarray, topo: Topology, mixed_area: str = "meyer") -> CellGeometry:
    """Every geometric column of ``cells.parquet`` for any polygon mesh."""
    C, _ = geometry.centroids(X, topo)
    sc = geometry.shape_matrix(X, C, topo)
    eigs = np.stack([0.5 * (sc.trace + sc.gap), 0.5 * (sc.trace - sc.gap)], axis=1)
    _, axes = geometry.principal_axes(sc.M, sc.normal)
    perim = geometry.perimeter(X, topo)
    curv = geometry.curvature(X, topo, mixed_area)
    H = geometry.cell_curvature(curv, topo, "mean")
    K = geometry.cell_curvature(curv, topo, "gaussian")
    wall = geometry._norm(X[topo.fan_b] - X[topo.fan_a])
    min_wall = np.minimum.reduceat(wall, topo.offsets[:-1])
    fc = geometry.fan_triangles(X, C, topo, mixed_area)
    ang = np.degrees(np.arctan2(fc.s[:, None], fc.dots)).min(axis=1)
    min_ang = np.minimum.reduceat(ang, topo.offsets[:-1])
    return CellGeometry(C, sc.normal, sc.area, perim, eigs, axes, sc.M, H, K, min_wall, min_ang)


def primordium_boundary_vertices(tissue: Tissue) -> np.ndarray:
    """Indices of the vertices on the outline of the primordium."""
    topo = tissue.topology
    in_p = tissue.region[topo.fan_cell] == PRIMORDIUM
    p_verts = np.zeros(topo.n_vertices, bool)
    o_verts = np.zeros(topo.n_vertices, bool)
    p_verts[topo.fan_a[in_p]] = True
    o_verts[topo.fan_a[~in_p]] = True
    return np.nonzero(p_verts & o_verts)[0]


def height(X: np.ndarray, centroid: np.ndarray, tissue: Tissue) -> float:
    """Primordium height h (Eq. heightOfPrimordium)."""
    base = X[primordium_boundary_vertices(tissue)].mean(axis=0)
    return float(np.linalg.norm(centroid[tissue.top_cell] - base))


def radial_frame(centroid: np.ndarray, normal: np.ndarray, top_cell: int):
    """Unit radial and orthoradial directions of every cell (NaN for the top cell)."""
    d = centroid - centroid[top_cell]
    d = d - normal * np.einsum("ci,ci->c", d, normal)[:, None]
    n = np.linalg.norm(d, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = d / n[:, None]
    r[n == 0] = np.nan
    o = geometry._cross(normal, r)
    return r, o


def project(values: np.ndarray, axes: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Component along ``direction`` of the tensor with principal ``values`` on ``axes``."""
    c1 = np.einsum("ci,ci->c", axes[:, 0], direction)
    c2 = np.einsum("ci,ci->c", axes[:, 1], direction)
    return values[:, 0] * c1 ** 2 + values[:, 1] * c2 ** 2


def cell_rows(tissue: Tissue, geo: CellGeometry, growth_step=None) -> dict:
    """Columns of ``cells.parquet`` for one step (one entry per cell)."""
    n = tissue.n_cells
    r, o = radial_frame(geo.centroid, geo.normal, tissue.top_cell)
    ux, uy = geometry.intrinsic_frame(geo.normal)
    rest = tissue.rest_shape
    M0 = (rest[:, 0, None, None] * np.einsum("ci,cj->cij", geo.axes[:, 0], geo.axes[:, 0])
          + rest[:, 1, None, None] * np.einsum("ci,cj->cij", geo.axes[:, 1], geo.axes[:, 1]))

    def comp(T, a, b):
        return np.einsum("ci,cij,cj->c", a, T, b)

    rows = {
        "step": np.full(n, tissue.step, dtype=np.int64),
        "time": np.full(n, tissue.time),
        "cell": np.arange(n, dtype=np.int64),
        "region": tissue.region.astype(np.int8),
        "area": geo.area,
        "perimeter": geo.perimeter,
        "roundness": geometry.roundness(geo.area, geo.perimeter),
        "M_xx": comp(geo.M, ux, ux), "M_xy": comp(geo.M, ux, uy), "M_yy": comp(geo.M, uy, uy),
        "M0_xx": comp(M0, ux, ux), "M0_xy": comp(M0, ux, uy), "M0_yy": comp(M0, uy, uy),
        "M_major": geo.shape_eigs[:, 0], "M_minor": geo.shape_eigs[:, 1],
        "M0_major": rest[:, 0], "M0_minor": rest[:, 1],
        "centroid_x": geo.centroid[:, 0], "centroid_y": geo.centroid[:, 1], "centroid_z": geo.centroid[:, 2],
        "mean_curvature": geo.mean_curvature,
        "gaussian_curvature": geo.gaussian_curvature,
        "min_wall": geo.min_wall,
    }
    if growth_step is not None:
        g = growth_step
        s = rest.sum(axis=1)
        rows.update({
            "kappa": g.kappa,
            "stress_major": g.stress[:, 0], "stress_minor": g.stress[:, 1],
            "stress_radial": project(g.stress, geo.axes, r),
            "stress_orthoradial": project(g.stress, geo.axes, o),
            "stress_anisotropy": np.abs(g.stress[:, 0] - g.stress[:, 1]),
            "growth_major": g.rate[:, 0] / s, "growth_minor": g.rate[:, 1] / s,
            "growth_radial": project(g.rate, geo.axes, r) / s,
            "growth_orthoradial": project(g.rate, geo.axes, o) / s,
            "stiffness_major": g.stiffness[:, 0], "stiffness_minor": g.stiffness[:, 1],
            "stiffness_radial": project(np.nan_to_num(g.stiffness), geo.axes, r),
            "stiffness_orthoradial": project(np.nan_to_num(g.stiffness), geo.axes, o),
        })
        rows["principal_axis_x"] = geo.axes[:, 0, 0]
        rows["principal_axis_y"] = geo.axes[:, 0, 1]
        rows["principal_axis_z"] = geo.axes[:, 0, 2]
    return rows
