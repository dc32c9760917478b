"""Elastic shape energy with a co-rotating (coaxial) rest shape.

``U_el = sum_c mu A_c ||M_c - M0_c||^2 / tr(M0_c)^2 + lambda/2 A_c tr(M_c - M0_c)^2 / tr(M0_c)^2``

M0 is kept coaxial with M (the authors' convention): it is stored as its two eigenvalues
``(a, b)`` along M's major and minor axes. With ``t = tr M``, ``g = l1 - l2`` (the
eigenvalue gap of M), ``s = a + b`` and ``d = a - b``,
``||M - M0||^2 = ((t - s)^2 + (g - d)^2) / 2``.  The energy depends on the vertices only
through the area, ``t`` and ``g``, so it is invariant under rigid motions and never needs
an in-plane basis.  ``g`` has a cone at round cells (``g = 0``); ``gap_smoothing = delta``
replaces it by ``sqrt(g^2 + (delta s)^2)``, which is smooth, and ``d`` by
``sign(d) sqrt(d^2 + (delta s)^2)`` so that a cell at its rest shape still has no energy.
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
        eps2 = (gap_smoothing * s) ** 2
        G = np.sqrt(gap * gap + eps2)
        dGdg = gap / G
        # smooth the rest-shape gap the same way, so a cell at its rest shape has no energy
        d = np.sign(d) * np.sqrt(d * d + eps2)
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


def transport(normal_from: np.ndarray, normal_to: np.ndarray) -> np.ndarray:
    """Minimal rotations taking each unit ``normal_from`` to ``normal_to``, (n, 3, 3).

    ``R = I + [v]x + [v]x^2 / (1 + c)`` with ``v = n0 x n`` and ``c = n0 . n``
    (Rodrigues' formula without trigonometry; defined for every c > -1).
    """
    v = np.cross(normal_from, normal_to)
    c = np.einsum("ci,ci->c", normal_from, normal_to)
    K = _skew(v)
    return np.eye(3) + K + (K @ K) / (1.0 + c)[:, None, None]


def _skew(v):
    z = np.zeros(len(v))
    return np.stack([np.stack([z, -v[:, 2], v[:, 1]], 1),
                     np.stack([v[:, 2], z, -v[:, 0]], 1),
                     np.stack([-v[:, 1], v[:, 0], z], 1)], 1)


def material_value_and_grad(M, area, trace, normal, rest, rest_normal, mu, lam=0.0):
    """Elastic energy with the rest shape attached to the material (not to M's axes).

    The rest shape is a tangent tensor ``T0`` of the plane with normal ``n0`` (the cell's
    normal when it last grew); it is carried to the cell's current plane by the minimal
    rotation ``R(n0 -> n)``: ``M0 = R T0 R^T``. The energy is the paper's equation read
    literally, ``mu A ||M - M0||^2 / tr(M0)^2 + lambda/2 A tr(M - M0)^2 / tr(M0)^2``:
    smooth everywhere, invariant under a rigid motion of the tissue together with its rest
    shapes, and free of any in-plane basis.

    Returns
    -------
    energy, dA, dt, dM, dn
        Per-cell energy and its partial derivatives with respect to the area, tr M, the
        tangent tensor M (n, 3, 3) and the unit normal n (n, 3).
    """
    R = transport(rest_normal, normal)
    M0 = R @ rest @ R.transpose(0, 2, 1)
    s = np.einsum("cii->c", rest)
    inv_s2 = 1.0 / (s * s)
    diff = M - M0
    f2 = np.einsum("cij,cij->c", diff, diff)
    dtr = trace - s
    dens = (mu * f2 + 0.5 * lam * dtr * dtr) * inv_s2
    energy = area * dens
    coef = 2.0 * mu * area * inv_s2
    dM = coef[:, None, None] * diff
    dt = lam * area * dtr * inv_s2
    # d/dn of -coef <M, R T0 R^T> = -2 coef <M R T0, dR/dn_k>
    G = -2.0 * coef[:, None, None] * (M @ R @ rest)
    dn = _rotation_normal_grad(G, rest_normal, normal)
    return energy, dens, dt, dM, dn


def _rotation_normal_grad(G, n0, n):
    """``sum_ij G_ij dR_ij/dn_k`` for R = transport(n0, n), per cell, (n_cells, 3)."""
    v = np.cross(n0, n)
    c = np.einsum("ci,ci->c", n0, n)
    q = 1.0 / (1.0 + c)
    K = _skew(v)
    K2 = K @ K
    out = np.empty_like(n)
    for k in range(3):
        e = np.zeros_like(n)
        e[:, k] = 1.0
        dv = np.cross(n0, e)
        dK = _skew(dv)
        dK2 = dK @ K + K @ dK
        dR = dK + q[:, None, None] * dK2 - (q * q * n0[:, k])[:, None, None] * K2
        out[:, k] = np.einsum("cij,cij->c", G, dR)
    return out
