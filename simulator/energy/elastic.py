"""Elastic shape energy with a co-rotating (coaxial) rest shape.

``U_el = sum_c mu A_c ||M_c - M0_c||^2 / tr(M0_c)^2 + lambda/2 A_c tr(M_c - M0_c)^2 / tr(M0_c)^2``

M0 is kept coaxial with M (the authors' convention): it is stored as its two eigenvalues
``(a, b)`` along M's major and minor axes. With ``t = tr M``, ``g = l1 - l2`` (the
eigenvalue gap of M), ``s = a + b`` and ``d = a - b``,
``||M - M0||^2 = ((t - s)^2 + (g - d)^2) / 2``.  The energy depends on the vertices only
through the area, ``t`` and ``g``, so it is invariant under rigid motions and never needs
an in-plane basis.  ``g`` has a cone at round cells (``g = 0``); ``gap_smoothing = delta``
replaces it by ``sqrt(g^2 + (delta s)^2)``, which is smooth.
"""
from __future__ import annotations

import numpy as np


def value_and_grad(area, trace, gap, rest_shape, mu, lam=0.0, gap_smoothing=0.0):
    """Per-cell elastic energy and its partial derivatives.

    Parameters
    ----------
    area, trace, gap : ndarray (n_cells,)
        Cell area A, tr M and the eigenvalue gap of M.
    rest_shape : ndarray (n_cells, 2)
        Rest-shape eigenvalues along M's major and minor axes.
    mu, lam : float or ndarray
        Lame parameters.
    gap_smoothing : float
        Relative smoothing of the gap (0 is the authors' exact form).

    Returns
    -------
    energy : ndarray (n_cells,)
    dA, dt, dg : ndarray (n_cells,)
        Partial derivatives of each cell's energy.
    """
    s = rest_shape[:, 0] + rest_shape[:, 1]
    d = rest_shape[:, 0] - rest_shape[:, 1]
    if gap_smoothing > 0:
        G = np.sqrt(gap * gap + (gap_smoothing * s) ** 2)
        dGdg = gap / G
    else:
        G, dGdg = gap, 1.0
    inv_s2 = 1.0 / (s * s)
    dt_ = trace - s
    dg_ = G - d
    dens = (mu * 0.5 * (dt_ * dt_ + dg_ * dg_) + 0.5 * lam * dt_ * dt_) * inv_s2
    energy = area * dens
    dA = dens
    dt = area * (mu + lam) * dt_ * inv_s2
    dg = area * mu * dg_ * inv_s2 * dGdg
    return energy, dA, dt, dg
