"""Total mechanical energy ``U = U_elastic + U_bending - P V`` with its exact gradient.

:func:`assemble` builds an :class:`EnergyModel` from a scene's mechanics; a model only
computes the terms it needs (``mu_b = 0`` skips the fan triangulation entirely,
``P = 0`` the volume).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import geometry
from ..tissue import Topology
from . import bending, elastic, pressure


@dataclass(frozen=True)
class EnergyTerms:
    elastic: float
    bending: float
    pressure: float
    volume: float
    cell_elastic: np.ndarray
    grad: np.ndarray | None

    @property
    def total(self) -> float:
        return self.elastic + self.bending + self.pressure


@dataclass(frozen=True)
class EnergyModel:
    """Parameters of the tissue energy.

    Attributes
    ----------
    mu : float
        Elastic stiffness (Lame's second parameter).
    lam : float
        Lame's first parameter (0 in the paper's main runs).
    mu_b : float
        Bending stiffness.
    pressure : float
        Pressure P of the ``-P V`` term.
    H0 : float
        Spontaneous mean curvature at every node.
    mixed_area : {"meyer", "barycentric"}
    gap_smoothing : float
        0 for the authors' exact co-rotating elastic term; > 0 smooths its cone.
    """

    mu: float = 1.0
    lam: float = 0.0
    mu_b: float = 0.1
    pressure: float = 0.0125875
    H0: float = 0.0
    mixed_area: str = "meyer"
    gap_smoothing: float = 0.0

    def evaluate(self, X: np.ndarray, topo: Topology, rest_shape: np.ndarray, grad: bool = True) -> EnergyTerms:
        """Energy terms at vertex positions ``X`` (n_vertices, 3) and, if asked, dU/dX."""
        C, ccache = geometry.centroids(X, topo)
        sc = geometry.shape_matrix(X, C, topo)
        e_cell, dA, dt, dg = elastic.value_and_grad(sc.area, sc.trace, sc.gap, rest_shape,
                                                    self.mu, self.lam, self.gap_smoothing)
        E_el = float(e_cell.sum())
        E_b = 0.0
        E_p, V = 0.0, 0.0
        if grad:
            gX, gC = geometry.shape_matrix_backward(dA, dt, dg, sc, topo)
        if self.mu_b != 0:
            fc = geometry.fan_triangles(X, C, topo, self.mixed_area)
            E_b, glap, garea = bending.value_and_grad(fc.lap, fc.area_node, self.mu_b, self.H0)
            if grad:
                bX, bC = geometry.fan_backward(glap, garea, fc, topo, self.mixed_area)
                gX += bX
                gC += bC
        if self.pressure != 0 or not grad:
            V = geometry.volume(X, C, topo)
            E_p = -self.pressure * V
            if grad and self.pressure != 0:
                pX, pC = geometry.volume_backward(-self.pressure, X, C, topo)
                gX += pX
                gC += pC
        G = None
        if grad:
            G = gX + geometry.centroids_backward(gC, ccache, topo)
        return EnergyTerms(E_el, E_b, E_p, V, e_cell, G)


def assemble(mechanics) -> EnergyModel:
    """Build the energy model from a scene's ``mechanics`` and ``formulation`` sections."""
    return EnergyModel(**mechanics)
