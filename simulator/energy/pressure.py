"""Pressure term ``U_p = -P V`` with V the cone volume from the origin over the cell fans."""
from __future__ import annotations

from .. import geometry


def value_and_grad(X, C, topo, pressure):
    """Return ``(-P V, dU/dX, dU/dC, V)``."""
    V = geometry.volume(X, C, topo)
    gX, gC = geometry.volume_backward(-pressure, X, C, topo)
    return -pressure * V, gX, gC, V
