"""Optional convexity barrier on the centroid fan: keeps cells from folding or pinching.

The shape-matrix energy hardly sees wall lengths or corner angles (the paper's point: M is
robust to a shrinking wall), so a polygon tissue has about one soft in-plane mode per cell.
Under strongly anisotropic growth an exact minimiser follows these modes until a wall
vanishes or a cell folds over its own centroid; there the fan triangulation degenerates
and no minimiser converges (the authors' derivative-free runs stopped short of it). This
term watches ``phi_k = n_c a_k / (2 A_c)``, the area of fan triangle k relative to the
cell's mean fan triangle (1 for a regular polygon): it is zero for ``phi >= phi_min`` and
``k (phi_min / phi - 1)^2`` below, C1 at ``phi_min`` and infinite as a triangle degenerates
(a wall shrinking to nothing, or the centroid reaching a wall). ``k = 0`` switches it off
(the authors' model).
"""
from __future__ import annotations

import numpy as np


def value_and_grad(signed_area2, area, sides, fan_cell, phi_min, stiffness):
    """Barrier energy and its partial derivatives.

    Parameters
    ----------
    signed_area2 : ndarray (n_fan,)
        Twice the signed area of every fan triangle in its cell's plane.
    area : ndarray (n_cells,)
    sides : ndarray (n_cells,)
    fan_cell : ndarray (n_fan,)

    Returns
    -------
    energy : float
        ``inf`` if a fan triangle is degenerate or inverted.
    d_signed_area2 : ndarray (n_fan,)
    d_area : ndarray (n_cells,)
    """
    scale = sides[fan_cell] / (2.0 * area[fan_cell])
    phi = signed_area2 * scale
    ga = np.zeros_like(phi)
    gA = np.zeros_like(area)
    low = phi < phi_min
    if not np.any(low):
        return 0.0, ga, gA
    if np.any(phi[low] <= 0):
        return float("inf"), ga, gA
    p = phi[low]
    r = phi_min / p - 1.0
    energy = float(stiffness * np.sum(r * r))
    dphi = -2.0 * stiffness * r * phi_min / (p * p)
    ga[low] = dphi * scale[low]
    gA = np.bincount(fan_cell[low], weights=-dphi * p / area[fan_cell[low]], minlength=len(area))
    return energy, ga, gA
