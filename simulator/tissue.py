"""The tissue state: vertex positions, cell polygons, fixed base, regions, rest shapes.

Cells are stored once as CSR polygons (``offsets``, ``indices``), counter-clockwise seen
from outside the dome, so that every cell normal points outwards. Every hot computation
works on the *fan triangles* derived from them: triangle ``t`` joins the centroid of cell
``fan_cell[t]`` to the cell edge ``(fan_a[t], fan_b[t])``.  A topology change (division)
rebuilds these arrays once; nothing loops over cells per energy evaluation.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

MERISTEM, BOUNDARY, PRIMORDIUM = 0, 1, 2
REGION_NAMES = {MERISTEM: "meristem", BOUNDARY: "boundary", PRIMORDIUM: "primordium"}


@dataclass(frozen=True)
class Topology:
    """Cell polygons and the fan triangulation derived from them.

    Parameters
    ----------
    n_vertices : int
        Number of vertices.
    offsets : ndarray of int, shape (n_cells + 1,)
        CSR offsets into ``indices``.
    indices : ndarray of int, shape (offsets[-1],)
        Vertex indices of every cell, counter-clockwise seen from outside.
    """

    n_vertices: int
    offsets: np.ndarray
    indices: np.ndarray
    fan_cell: np.ndarray = field(init=False, repr=False)
    fan_a: np.ndarray = field(init=False, repr=False)
    fan_b: np.ndarray = field(init=False, repr=False)
    sides: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        offsets = np.asarray(self.offsets, dtype=np.int64)
        indices = np.asarray(self.indices, dtype=np.int64)
        sides = np.diff(offsets)
        if np.any(sides < 3):
            raise ValueError("every cell needs at least 3 vertices")
        n_cells = len(sides)
        fan_cell = np.repeat(np.arange(n_cells), sides)
        pos = np.arange(len(indices))
        nxt = pos + 1
        last = offsets[1:] - 1
        nxt[last] = offsets[:-1]
        object.__setattr__(self, "offsets", offsets)
        object.__setattr__(self, "indices", indices)
        object.__setattr__(self, "sides", sides)
        object.__setattr__(self, "fan_cell", fan_cell)
        object.__setattr__(self, "fan_a", indices)
        object.__setattr__(self, "fan_b", indices[nxt])

    @property
    def n_cells(self) -> int:
        return len(self.sides)

    @property
    def n_fan(self) -> int:
        return len(self.indices)

    @classmethod
    def from_polygons(cls, polygons, n_vertices: int | None = None) -> "Topology":
        """Build from a list of vertex-index sequences."""
        polygons = [np.asarray(p, dtype=np.int64) for p in polygons]
        offsets = np.concatenate([[0], np.cumsum([len(p) for p in polygons])])
        indices = np.concatenate(polygons) if polygons else np.zeros(0, np.int64)
        if n_vertices is None:
            n_vertices = int(indices.max()) + 1 if len(indices) else 0
        return cls(n_vertices, offsets, indices)

    def polygons(self) -> list[np.ndarray]:
        return [self.indices[self.offsets[c]:self.offsets[c + 1]] for c in range(self.n_cells)]

    def cell_sum(self, values: np.ndarray) -> np.ndarray:
        """Sum per-fan-triangle values (first axis) into per-cell values."""
        return np.add.reduceat(values, self.offsets[:-1], axis=0)

    @cached_property
    def edge_list(self) -> np.ndarray:
        """Unique undirected edges (walls) as an (n_edges, 2) array with sorted rows."""
        e = np.sort(np.stack([self.fan_a, self.fan_b], axis=1), axis=1)
        return np.unique(e, axis=0)

    def boundary_vertices(self) -> np.ndarray:
        """Boolean mask of vertices on an edge used by a single cell."""
        e = np.sort(np.stack([self.fan_a, self.fan_b], axis=1), axis=1)
        uniq, counts = np.unique(e, axis=0, return_counts=True)
        mask = np.zeros(self.n_vertices, dtype=bool)
        mask[uniq[counts == 1].ravel()] = True
        return mask

    def cell_adjacency(self):
        """Sparse cell-cell adjacency (cells sharing an edge), a CSR matrix computed once per
        topology (the height of the control patch reads it at every step): read it, do not
        modify it."""
        return self._cell_adjacency

    @cached_property
    def _cell_adjacency(self):
        from scipy.sparse import coo_matrix

        e = np.sort(np.stack([self.fan_a, self.fan_b], axis=1), axis=1)
        key = e[:, 0] * self.n_vertices + e[:, 1]
        order = np.argsort(key, kind="stable")
        k = key[order]
        same = np.nonzero(k[1:] == k[:-1])[0]
        c1 = self.fan_cell[order[same]]
        c2 = self.fan_cell[order[same + 1]]
        n = self.n_cells
        data = np.ones(2 * len(c1))
        return coo_matrix((data, (np.r_[c1, c2], np.r_[c2, c1])), shape=(n, n)).tocsr()


@dataclass(frozen=True)
class Tissue:
    """Complete simulation state between steps.

    Attributes
    ----------
    vertices : ndarray (n_vertices, 3)
    topology : Topology
    fixed : ndarray of bool (n_vertices,)
        Vertices held in place (the base ring).
    region : ndarray of int8 (n_cells,)
        ``MERISTEM``, ``BOUNDARY`` or ``PRIMORDIUM``.
    rest_tensor : ndarray (n_cells, 3, 3)
        Rest shape M0 as a tangent tensor of the plane with normal ``rest_normal`` (the
        cell's plane when it last grew), in world coordinates: no in-plane basis.
    rest_normal : ndarray (n_cells, 3)
    growth_rate : ndarray (n_cells,)
        Input Lockhart rate kappa of every cell (kappa_f or kappa_s).
    initial_area : ndarray (n_cells,)
        Area at the start of growth, for the division threshold.
    top_cell : int
        The primordium cell whose centroid defines the top for the height h.
    step, time : int, float
    control_cell : int
        Centre of a same-sized non-primordium patch (the primordium mirrored through the
        summit), whose height is the non-primordial reference of
        fig:primiordia-nonprimiordia-ChangeComparision; -1 if none.
    """

    vertices: np.ndarray
    topology: Topology
    fixed: np.ndarray
    region: np.ndarray
    rest_tensor: np.ndarray
    rest_normal: np.ndarray
    growth_rate: np.ndarray
    initial_area: np.ndarray
    top_cell: int
    step: int = 0
    time: float = 0.0
    control_cell: int = -1

    @property
    def n_cells(self) -> int:
        return self.topology.n_cells

    @property
    def n_vertices(self) -> int:
        return self.topology.n_vertices

    def with_(self, **changes) -> "Tissue":
        return replace(self, **changes)

    def rest_for(self, frame: str):
        """The rest shapes in the form the energy takes for ``frame``.

        ``"material"``: a :class:`~simulator.energy.RestShape` (tensor, normal);
        ``"coaxial"``: the eigenvalues along M's current major and minor axes (n, 2).
        """
        if frame == "material":
            from .energy import RestShape

            return RestShape(self.rest_tensor, self.rest_normal)
        return self.rest_shape

    @property
    def rest_shape(self) -> np.ndarray:
        """Rest-shape eigenvalues along the current M's major and minor axes, (n_cells, 2)."""
        from . import geometry
        from .energy.elastic import transport

        C, _ = geometry.centroids(self.vertices, self.topology)
        sc = geometry.shape_matrix(self.vertices, C, self.topology)
        _, axes = geometry.principal_axes(sc.M, sc.normal)
        R = transport(self.rest_normal, sc.normal)
        M0 = R @ self.rest_tensor @ R.transpose(0, 2, 1)
        return np.einsum("cki,cij,ckj->ck", axes, M0, axes)
