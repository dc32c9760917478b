"""Helfrich bending on the centroid-fan triangulation (Meyer et al. discretisation).

``U_b = 2 mu_b sum_i A_i (H_i - H0_i)^2`` over every vertex and every cell centroid, with
``H_i = |k_i| / (4 A_i)`` the unsigned mean curvature from the unnormalised cotangent sum
``k_i`` and ``A_i`` the node's mixed area (the authors' weighting; the main text omits it).
With ``H0 = 0`` this is ``mu_b / 8 sum_i |k_i|^2 / A_i``: smooth, no square root.
"""
from __future__ import annotations

import numpy as np


def value_and_grad(lap, area_node, mu_b, H0=0.0):
    """Bending energy and its gradient with respect to ``lap`` and ``area_node``.

    Parameters
    ----------
    lap : ndarray (n_nodes, 3)
        Unnormalised cotangent sums k_i.
    area_node : ndarray (n_nodes,)
        Mixed areas A_i.
    mu_b : float
        Bending stiffness.
    H0 : float or ndarray (n_nodes,)
        Spontaneous mean curvature per node.

    Returns
    -------
    energy : float
    glap : ndarray (n_nodes, 3)
    garea : ndarray (n_nodes,)
    """
    k2 = np.einsum("ij,ij->i", lap, lap)
    if np.all(np.asarray(H0) == 0):
        energy = mu_b / 8.0 * np.sum(k2 / area_node)
        glap = (mu_b / 4.0 / area_node)[:, None] * lap
        garea = -mu_b / 8.0 * k2 / area_node ** 2
        return float(energy), glap, garea
    H0 = np.broadcast_to(np.asarray(H0, dtype=float), area_node.shape)
    kn = np.sqrt(k2)
    safe = np.where(kn > 0, kn, 1.0)
    energy = 2.0 * mu_b * np.sum(k2 / (16.0 * area_node) - 0.5 * H0 * kn + area_node * H0 ** 2)
    glap = 2.0 * mu_b * (1.0 / (8.0 * area_node) - 0.5 * H0 / safe)[:, None] * lap
    garea = 2.0 * mu_b * (-k2 / (16.0 * area_node ** 2) + H0 ** 2)
    return float(energy), glap, garea
