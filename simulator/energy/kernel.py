"""Fused compiled kernel for :meth:`simulator.energy.EnergyModel.evaluate`.

One numba function computes the total energy ``U = U_elastic + U_bending - P V`` (plus
the optional convexity barrier) and its exact gradient with plain loops over cells and fan
triangles. It reproduces, term by term, the vectorised NumPy reference
(``geometry.centroids``, ``geometry.shape_matrix`` and ``shape_matrix_backward``,
``elastic.value_and_grad`` or, for material-frame rest shapes,
``elastic.material_value_and_grad``, ``barrier.value_and_grad``,
``geometry.fan_triangles`` and
``fan_backward``, ``bending.value_and_grad``, ``geometry.volume`` and ``volume_backward``,
``geometry.centroids_backward``), which stays the reference implementation; the two agree
to round-off (tests/energy/test_kernel.py).

Passes:

1. per cell: vertex mean, fan centroid, vector area, shape matrix, barrier, elastic energy
   and (if the gradient is asked for) its backward into the vertex gradient ``gX`` and the
   centroid gradient ``gC``. The barrier enters the backward through the doubled signed
   fan-triangle areas and the cell area. If a fan triangle below ``barrier_min`` is
   degenerate or inverted the barrier is ``inf`` and, as in the NumPy path, adds nothing to
   the gradient: :func:`evaluate` then recomputes the gradient without the barrier;
2. per fan triangle: cotangent Laplacian and mixed areas on the centroid fan (bending),
   the enclosed volume and its gradient;
3. per node: Helfrich bending energy and its partials; then per fan triangle the fan
   backward;
4. per cell: the centroid backward, which turns ``gC`` into vertex gradients, together
   with the vector-area part of the elastic backward.

Small vectors and 3x3 matrices are tuples (kept in registers); the only allocations are
the per-call work arrays. Everything is compiled with ``cache=True`` (the cache lives in
``__pycache__``), so later processes reuse the compiled code.
"""
from __future__ import annotations

import numba
import numpy as np

MIXED_AREA_CODES = {"meyer": 0, "barycentric": 1}

_jit = numba.njit(cache=True, error_model="numpy")

# Divisions are slow; constant divisors become multiplications (a last-bit difference from
# the NumPy reference at most).
THIRD = 1.0 / 3.0
SIXTH = 1.0 / 6.0
TWELFTH = 1.0 / 12.0


# ---------------------------------------------------------------------------------------
# 3-vectors and row-major 3x3 matrices as tuples
# ---------------------------------------------------------------------------------------
@_jit
def _row(A, i):
    return (A[i, 0], A[i, 1], A[i, 2])


@_jit
def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@_jit
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@_jit
def _scale(a, f):
    return (a[0] * f, a[1] * f, a[2] * f)


@_jit
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@_jit
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@_jit
def _mm(A, B):
    return (A[0] * B[0] + A[1] * B[3] + A[2] * B[6],
            A[0] * B[1] + A[1] * B[4] + A[2] * B[7],
            A[0] * B[2] + A[1] * B[5] + A[2] * B[8],
            A[3] * B[0] + A[4] * B[3] + A[5] * B[6],
            A[3] * B[1] + A[4] * B[4] + A[5] * B[7],
            A[3] * B[2] + A[4] * B[5] + A[5] * B[8],
            A[6] * B[0] + A[7] * B[3] + A[8] * B[6],
            A[6] * B[1] + A[7] * B[4] + A[8] * B[7],
            A[6] * B[2] + A[7] * B[5] + A[8] * B[8])


@_jit
def _mv(A, x):
    return (A[0] * x[0] + A[1] * x[1] + A[2] * x[2],
            A[3] * x[0] + A[4] * x[1] + A[5] * x[2],
            A[6] * x[0] + A[7] * x[1] + A[8] * x[2])


@_jit
def _m_scale(A, f):
    return (A[0] * f, A[1] * f, A[2] * f, A[3] * f, A[4] * f, A[5] * f, A[6] * f, A[7] * f, A[8] * f)


@_jit
def _scatter(G, i, g):
    G[i, 0] += g[0]
    G[i, 1] += g[1]
    G[i, 2] += g[2]


@_jit
def _T(ra, rb):
    """``ra ra^T + rb rb^T + (ra rb^T + rb ra^T) / 2`` (symmetric), row-major 9-tuple."""
    t00 = ra[0] * ra[0] + rb[0] * rb[0] + 0.5 * (ra[0] * rb[0] + ra[0] * rb[0])
    t11 = ra[1] * ra[1] + rb[1] * rb[1] + 0.5 * (ra[1] * rb[1] + ra[1] * rb[1])
    t22 = ra[2] * ra[2] + rb[2] * rb[2] + 0.5 * (ra[2] * rb[2] + ra[2] * rb[2])
    t01 = ra[0] * ra[1] + rb[0] * rb[1] + 0.5 * (ra[0] * rb[1] + ra[1] * rb[0])
    t02 = ra[0] * ra[2] + rb[0] * rb[2] + 0.5 * (ra[0] * rb[2] + ra[2] * rb[0])
    t12 = ra[1] * ra[2] + rb[1] * rb[2] + 0.5 * (ra[1] * rb[2] + ra[2] * rb[1])
    return (t00, t01, t02, t01, t11, t12, t02, t12, t22)


# ---------------------------------------------------------------------------------------
# One fan triangle (centroid y0, vertices y1, y2) of the bending discretisation
# ---------------------------------------------------------------------------------------
@_jit
def _fan_geometry(y0, y1, y2):
    """Edges ``u_j = y_j+1 - y_j``, ``v_j = y_j+2 - y_j``, ``dots_j = u_j . v_j``, the
    cross product ``u_0 x v_0``, its norm ``s`` and ``1/s``, the cotangents and the squared lengths
    ``sq_j = |u_j+1|^2`` of the edges opposite each corner (geometry.fan_triangles)."""
    u0 = _sub(y1, y0)
    u1 = _sub(y2, y1)
    u2 = _sub(y0, y2)
    v0 = _sub(y2, y0)
    v1 = _sub(y0, y1)
    v2 = _sub(y1, y2)
    d0 = _dot(u0, v0)
    d1 = _dot(u1, v1)
    d2 = _dot(u2, v2)
    cr = _cross(u0, v0)
    s = np.sqrt(_dot(cr, cr))
    inv_s = 1.0 / s
    k0 = d0 * inv_s
    k1 = d1 * inv_s
    k2 = d2 * inv_s
    sq0 = _dot(u1, u1)
    sq1 = _dot(u2, u2)
    sq2 = _dot(u0, u0)
    return u0, u1, u2, v0, v1, v2, d0, d1, d2, cr, s, inv_s, k0, k1, k2, sq0, sq1, sq2


@_jit
def _obtuse_case(d0, d1, d2):
    """0 for a non-obtuse triangle, else 1 + the first obtuse corner."""
    if d0 < 0:
        return 1
    if d1 < 0:
        return 2
    if d2 < 0:
        return 3
    return 0


@_jit
def _lap_corner_backward(gk, u, v, k_j1, k_j2):
    """Backward of ``lap_j = -(cot_j2 u_j + cot_j1 v_j)``.

    Returns the increments of gcot_j2 and gcot_j1 and the gradients gu (to y_j1), gv (to
    y_j2); y_j receives ``-(gu + gv)``."""
    return -_dot(gk, u), -_dot(gk, v), _scale(gk, -k_j2), _scale(gk, -k_j1)


# ---------------------------------------------------------------------------------------
# The kernel
# ---------------------------------------------------------------------------------------
@_jit
def energy_kernel(X, offsets, fan_a, fan_b, rest, material, rest_tensor, rest_normal,
                  mu, lam, mu_b, pressure, H0, barycentric, gap_smoothing,
                  barrier_min, barrier_stiffness, want_grad, want_volume):
    """Energy terms and gradient.

    Parameters
    ----------
    X : float64 (n_vertices, 3)
    offsets : int64 (n_cells + 1,)
    fan_a, fan_b : int64 (n_fan,)
    rest : float64 (n_cells, 2)
        Coaxial rest-shape eigenvalues (unused, may be (0, 2), when ``material``).
    material : bool
        Rest shapes attached to the material (``elastic.material_value_and_grad``): the
        tangent tensors ``rest_tensor`` (n_cells, 3, 3) of the planes with unit normals
        ``rest_normal`` (n_cells, 3). Both may be empty when ``material`` is False.
    mu, lam, mu_b, pressure, H0, gap_smoothing : float
    barrier_min, barrier_stiffness : float
        The convexity barrier of :mod:`simulator.energy.barrier`, off when
        ``barrier_stiffness <= 0``.
    barycentric : bool
        True for barycentric node areas, False for Meyer's mixed areas.
    want_grad : bool
    want_volume : bool
        Compute the enclosed volume (the NumPy path does so when ``pressure != 0`` or
        when no gradient is asked for; otherwise the volume is reported as 0).

    Returns
    -------
    scalars : float64 (6,)
        elastic, bending, pressure (``-P V``), volume, barrier and 1.0 if a fan triangle
        below ``barrier_min`` is degenerate or inverted (barrier ``inf``; the gradient then
        still holds the barrier's partial contributions and must be recomputed without the
        barrier, see :func:`evaluate`), else 0.0.
    cell_e : float64 (n_cells,)
    G : float64 (n_vertices, 3), or (0, 3) without gradient.
    """
    nv = X.shape[0]
    nc = offsets.shape[0] - 1
    nn = nv + nc

    cell_e = np.empty(nc)
    C = np.empty((nc, 3))
    mean = np.empty((nc, 3))
    Wtot = np.empty(nc)
    nf = fan_a.shape[0]
    # per fan triangle: e1 x e2 of the centroid fan, its norm and 1/norm (1 at 0), for the
    # centroid backward
    tri_cr = np.empty((nf if want_grad else 0, 5))
    # per cell: half the gradient with respect to the vector area N
    gNc = np.empty((nc if want_grad else 0, 3))
    if want_grad:
        gX = np.zeros((nv, 3))
        gC = np.zeros((nc, 3))
    else:
        gX = np.zeros((0, 3))
        gC = np.zeros((0, 3))
    zero3 = (0.0, 0.0, 0.0)

    # -----------------------------------------------------------------------------------
    # Pass 1: per cell, centroid, shape matrix, elastic energy and its backward
    # -----------------------------------------------------------------------------------
    E_el = 0.0
    E_bar = 0.0
    inverted = False
    do_barrier = barrier_stiffness > 0.0
    bscale = 0.0
    for c in range(nc):
        t0 = offsets[c]
        t1 = offsets[c + 1]
        ns = t1 - t0
        m = zero3
        for t in range(t0, t1):
            m = _add(m, _row(X, fan_a[t]))
        inv_ns = 1.0 / ns
        m = _scale(m, inv_ns)
        mean[c, 0] = m[0]
        mean[c, 1] = m[1]
        mean[c, 2] = m[2]
        W = 0.0
        cs = zero3
        N = zero3
        for t in range(t0, t1):
            xa = _row(X, fan_a[t])
            xb = _row(X, fan_b[t])
            cr = _cross(_sub(xa, m), _sub(xb, m))
            crn = np.sqrt(_dot(cr, cr))
            if want_grad:
                tri_cr[t, 0] = cr[0]
                tri_cr[t, 1] = cr[1]
                tri_cr[t, 2] = cr[2]
                tri_cr[t, 3] = crn
                tri_cr[t, 4] = 1.0 / crn if crn > 0 else 1.0
            w = 0.5 * crn
            W += w
            mid = _add(_add(m, xa), xb)
            cs = _add(cs, _scale(_scale(mid, THIRD), w))
            N = _add(N, _cross(xa, xb))
        Wtot[c] = W
        cc = _scale(cs, 1.0 / W)
        C[c, 0] = cc[0]
        C[c, 1] = cc[1]
        C[c, 2] = cc[2]
        N = _scale(N, 0.5)
        area = np.sqrt(_dot(N, N))
        inv_area = 1.0 / area
        n = _scale(N, inv_area)
        # S = sum_t a_t T_t / 12, a_t = n . (ra x rb)
        s00 = 0.0
        s01 = 0.0
        s02 = 0.0
        s11 = 0.0
        s12 = 0.0
        s22 = 0.0
        for t in range(t0, t1):
            ra = _sub(_row(X, fan_a[t]), cc)
            rb = _sub(_row(X, fan_b[t]), cc)
            at = _dot(n, _cross(ra, rb))
            T = _T(ra, rb)
            s00 += at * T[0]
            s01 += at * T[1]
            s02 += at * T[2]
            s11 += at * T[4]
            s12 += at * T[5]
            s22 += at * T[8]
        s00 *= TWELFTH
        s01 *= TWELFTH
        s02 *= TWELFTH
        s11 *= TWELFTH
        s12 *= TWELFTH
        s22 *= TWELFTH
        S = (s00, s01, s02, s01, s11, s12, s02, s12, s22)
        P = (1.0 - n[0] * n[0], -n[0] * n[1], -n[0] * n[2],
             -n[1] * n[0], 1.0 - n[1] * n[1], -n[1] * n[2],
             -n[2] * n[0], -n[2] * n[1], 1.0 - n[2] * n[2])
        M = _mm(_mm(P, S), P)
        tr = M[0] + M[4] + M[8]
        h = 0.5 * tr
        # convexity barrier (barrier.value_and_grad): phi_t = sides a_t / (2 A) per fan triangle
        gA_bar = 0.0
        if do_barrier:
            bscale = ns / (2.0 * area)
            for t in range(t0, t1):
                ra = _sub(_row(X, fan_a[t]), cc)
                rb = _sub(_row(X, fan_b[t]), cc)
                phi = _dot(n, _cross(ra, rb)) * bscale
                if phi < barrier_min:
                    if phi <= 0:
                        inverted = True
                    else:
                        r = barrier_min / phi - 1.0
                        E_bar += barrier_stiffness * (r * r)
                        dphi = -2.0 * barrier_stiffness * r * barrier_min / (phi * phi)
                        gA_bar -= dphi * phi * inv_area
        if material:
            # elastic.material_value_and_grad: M0 = R T0 R^T, R = transport(n0 -> n)
            n0 = _row(rest_normal, c)
            T0 = (rest_tensor[c, 0, 0], rest_tensor[c, 0, 1], rest_tensor[c, 0, 2],
                  rest_tensor[c, 1, 0], rest_tensor[c, 1, 1], rest_tensor[c, 1, 2],
                  rest_tensor[c, 2, 0], rest_tensor[c, 2, 1], rest_tensor[c, 2, 2])
            v = _cross(n0, n)
            qr = 1.0 / (1.0 + _dot(n0, n))
            K = (0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
            K2 = _mm(K, K)
            R = (1.0 + K[0] + K2[0] * qr, K[1] + K2[1] * qr, K[2] + K2[2] * qr,
                 K[3] + K2[3] * qr, 1.0 + K[4] + K2[4] * qr, K[5] + K2[5] * qr,
                 K[6] + K2[6] * qr, K[7] + K2[7] * qr, 1.0 + K[8] + K2[8] * qr)
            RT0 = _mm(R, T0)
            Rt = (R[0], R[3], R[6], R[1], R[4], R[7], R[2], R[5], R[8])
            M0 = _mm(RT0, Rt)
            s_ = T0[0] + T0[4] + T0[8]
            inv_s2 = 1.0 / (s_ * s_)
            f2 = 0.0
            for k in range(9):
                dk = M[k] - M0[k]
                f2 += dk * dk
            dtr = tr - s_
            dens = (mu * f2 + 0.5 * lam * dtr * dtr) * inv_s2
            ec = area * dens
            cell_e[c] = ec
            E_el += ec
            if not want_grad:
                continue
            gA = dens + gA_bar
            gt = lam * area * dtr * inv_s2
            coef = 2.0 * mu * area * inv_s2
            gM = ((M[0] - M0[0]) * coef + gt, (M[1] - M0[1]) * coef, (M[2] - M0[2]) * coef,
                  (M[3] - M0[3]) * coef, (M[4] - M0[4]) * coef + gt, (M[5] - M0[5]) * coef,
                  (M[6] - M0[6]) * coef, (M[7] - M0[7]) * coef, (M[8] - M0[8]) * coef + gt)
            # dn_k = <G, dR/dn_k> with G = -2 coef M R T0: with H = G + q (G K^T + K^T G),
            # dn = h x n0 - q^2 <G, K^2> n0, h the axial vector of H's antisymmetric part
            G = _m_scale(_mm(M, RT0), -2.0 * coef)
            Kt = (K[0], K[3], K[6], K[1], K[4], K[7], K[2], K[5], K[8])
            GKt = _mm(G, Kt)
            KtG = _mm(Kt, G)
            H = (G[0] + qr * (GKt[0] + KtG[0]), G[1] + qr * (GKt[1] + KtG[1]), G[2] + qr * (GKt[2] + KtG[2]),
                 G[3] + qr * (GKt[3] + KtG[3]), G[4] + qr * (GKt[4] + KtG[4]), G[5] + qr * (GKt[5] + KtG[5]),
                 G[6] + qr * (GKt[6] + KtG[6]), G[7] + qr * (GKt[7] + KtG[7]), G[8] + qr * (GKt[8] + KtG[8]))
            hv = (H[7] - H[5], H[2] - H[6], H[3] - H[1])
            GK2 = 0.0
            for k in range(9):
                GK2 += G[k] * K2[k]
            gn_extra = _sub(_cross(hv, n0), _scale(n0, qr * qr * GK2))
            X1 = _mm(_mm(gM, P), S)
            gP = (X1[0] + X1[0], X1[1] + X1[3], X1[2] + X1[6],
                  X1[3] + X1[1], X1[4] + X1[4], X1[5] + X1[7],
                  X1[6] + X1[2], X1[7] + X1[5], X1[8] + X1[8])
            gn = _add(_scale(_mv(gP, n), -2.0), gn_extra)
        else:
            dev = (M[0] - h * P[0], M[1] - h * P[1], M[2] - h * P[2],
                   M[3] - h * P[3], M[4] - h * P[4], M[5] - h * P[5],
                   M[6] - h * P[6], M[7] - h * P[7], M[8] - h * P[8])
            dd = 0.0
            for k in range(9):
                dd += dev[k] * dev[k]
            gap = np.sqrt(2.0 * dd)
            # elastic energy (elastic.value_and_grad)
            s_ = rest[c, 0] + rest[c, 1]
            d_ = rest[c, 0] - rest[c, 1]
            if gap_smoothing > 0:
                gs_ = gap_smoothing * s_
                eps2 = gs_ * gs_
                Gg = np.sqrt(gap * gap + eps2)
                dGdg = gap / Gg
                # the rest-shape gap is smoothed the same way (zero energy at the rest shape)
                d_ = np.sign(d_) * np.sqrt(d_ * d_ + eps2)
            else:
                Gg = gap
                dGdg = 1.0
            inv_s2 = 1.0 / (s_ * s_)
            dt_ = tr - s_
            dg_ = Gg - d_
            dens = (mu * 0.5 * (dt_ * dt_ + dg_ * dg_) + 0.5 * lam * dt_ * dt_) * inv_s2
            ec = area * dens
            cell_e[c] = ec
            E_el += ec
            if not want_grad:
                continue
            gA = dens + gA_bar
            gt = area * (mu + lam) * dt_ * inv_s2
            gg = area * mu * dg_ * inv_s2 * dGdg
            # shape_matrix_backward
            safe_gap = gap if gap > 0 else 1.0
            gdev = _m_scale(dev, 2.0 * gg / safe_gap)
            gM = (gdev[0] + gt, gdev[1], gdev[2],
                  gdev[3], gdev[4] + gt, gdev[5],
                  gdev[6], gdev[7], gdev[8] + gt)
            X1 = _mm(_mm(gM, P), S)
            q = -0.5 * tr
            gP = (q * gdev[0] + X1[0] + X1[0], q * gdev[1] + X1[1] + X1[3], q * gdev[2] + X1[2] + X1[6],
                  q * gdev[3] + X1[3] + X1[1], q * gdev[4] + X1[4] + X1[4], q * gdev[5] + X1[5] + X1[7],
                  q * gdev[6] + X1[6] + X1[2], q * gdev[7] + X1[7] + X1[5], q * gdev[8] + X1[8] + X1[8])
            gn = _scale(_mv(gP, n), -2.0)
        gS = _mm(_mm(P, gM), P)
        gc = zero3
        for t in range(t0, t1):
            a = fan_a[t]
            b = fan_b[t]
            ra = _sub(_row(X, a), cc)
            rb = _sub(_row(X, b), cc)
            rab = _cross(ra, rb)
            at = _dot(n, rab)
            # ga = gS : T / 12 with T = ra ra^T + rb rb^T + (ra rb^T + rb ra^T) / 2
            gSra = _mv(gS, ra)
            gSrb = _mv(gS, rb)
            ga = (_dot(ra, gSra) + _dot(rb, gSrb) + 0.5 * (_dot(ra, gSrb) + _dot(rb, gSra))) * TWELFTH
            if do_barrier:
                phi = at * bscale
                if phi < barrier_min and phi > 0:
                    r = barrier_min / phi - 1.0
                    ga += -2.0 * barrier_stiffness * r * barrier_min / (phi * phi) * bscale
            # gT = gS a / 12: gra = 2 gT ra + gT rb, grb = 2 gT rb + gT ra
            f = at * TWELFTH
            gra = _add(_scale(_add(_scale(gSra, 2.0), gSrb), f), _scale(_cross(rb, n), ga))
            grb = _add(_scale(_add(_scale(gSrb, 2.0), gSra), f), _scale(_cross(n, ra), ga))
            gn = _add(gn, _scale(rab, ga))
            _scatter(gX, a, gra)
            _scatter(gX, b, grb)
            gc = _add(gc, _add(gra, grb))
        _scatter(gC, c, _scale(gc, -1.0))
        # n = N/|N|, area = |N|
        ndg = _dot(n, gn)
        gN = _add(_scale(_sub(gn, _scale(n, ndg)), inv_area), _scale(n, gA))
        gN = _scale(gN, 0.5)
        # N = sum_t Xa x Xb / 2: scattered in pass 4, with the centroid backward
        gNc[c, 0] = gN[0]
        gNc[c, 1] = gN[1]
        gNc[c, 2] = gN[2]

    # -----------------------------------------------------------------------------------
    # Pass 2: fan triangles (bending forward) and volume
    # -----------------------------------------------------------------------------------
    do_bend = mu_b != 0.0
    do_vol_grad = want_grad and pressure != 0.0
    nb = nn if do_bend else 0
    lap = np.zeros((nb, 3))
    area_node = np.zeros(nb)
    # per fan triangle: dots (3), u0 x v0 (3), 1/s, cot (3), sq (3), for the fan backward
    fan_geo = np.empty((nf if (do_bend and want_grad) else 0, 13))
    gvol = -pressure / 6.0
    V = 0.0
    if do_bend or want_volume:
        for c in range(nc):
            y0 = _row(C, c)
            nc_ = nv + c
            for t in range(offsets[c], offsets[c + 1]):
                a = fan_a[t]
                b = fan_b[t]
                y1 = _row(X, a)
                y2 = _row(X, b)
                if want_volume:
                    bc = _cross(y2, y0)
                    V += _dot(y1, bc)
                    if do_vol_grad:
                        _scatter(gX, a, _scale(bc, gvol))
                        _scatter(gX, b, _scale(_cross(y0, y1), gvol))
                        _scatter(gC, c, _scale(_cross(y1, y2), gvol))
                if not do_bend:
                    continue
                (u0, u1, u2, v0, v1, v2, d0, d1, d2, cr, s, inv_s,
                 k0, k1, k2, sq0, sq1, sq2) = _fan_geometry(y0, y1, y2)
                if want_grad:
                    fan_geo[t, 0] = d0
                    fan_geo[t, 1] = d1
                    fan_geo[t, 2] = d2
                    fan_geo[t, 3] = cr[0]
                    fan_geo[t, 4] = cr[1]
                    fan_geo[t, 5] = cr[2]
                    fan_geo[t, 6] = inv_s
                    fan_geo[t, 7] = k0
                    fan_geo[t, 8] = k1
                    fan_geo[t, 9] = k2
                    fan_geo[t, 10] = sq0
                    fan_geo[t, 11] = sq1
                    fan_geo[t, 12] = sq2
                # lap_j = -(cot_j2 u_j + cot_j1 v_j)
                _scatter(lap, nc_, _scale(_add(_scale(u0, k2), _scale(v0, k1)), -1.0))
                _scatter(lap, a, _scale(_add(_scale(u1, k0), _scale(v1, k2)), -1.0))
                _scatter(lap, b, _scale(_add(_scale(u2, k1), _scale(v2, k0)), -1.0))
                if barycentric:
                    p0 = s * SIXTH
                    p1 = p0
                    p2 = p0
                else:
                    case = _obtuse_case(d0, d1, d2)
                    if case > 0:
                        ta = 0.5 * s
                        p0 = (0.5 if case == 1 else 0.25) * ta
                        p1 = (0.5 if case == 2 else 0.25) * ta
                        p2 = (0.5 if case == 3 else 0.25) * ta
                    else:
                        p0 = (sq2 * k2 + sq1 * k1) / 8.0
                        p1 = (sq0 * k0 + sq2 * k2) / 8.0
                        p2 = (sq1 * k1 + sq0 * k0) / 8.0
                area_node[nc_] += p0
                area_node[a] += p1
                area_node[b] += p2
        V *= SIXTH

    # -----------------------------------------------------------------------------------
    # Pass 3: bending energy per node, then the fan backward
    # -----------------------------------------------------------------------------------
    E_b = 0.0
    if do_bend:
        quadratic = H0 == 0.0
        ng = nn if want_grad else 0
        glap = np.empty((ng, 3))
        garea = np.empty(ng)
        acc = 0.0
        for i in range(nn):
            l = _row(lap, i)
            k2 = _dot(l, l)
            An = area_node[i]
            iA = 1.0 / An
            if quadratic:
                acc += k2 * iA
                if want_grad:
                    fl = 0.25 * mu_b * iA
                    glap[i, 0] = fl * l[0]
                    glap[i, 1] = fl * l[1]
                    glap[i, 2] = fl * l[2]
                    garea[i] = -0.125 * mu_b * k2 * (iA * iA)
            else:
                kn = np.sqrt(k2)
                acc += 0.0625 * k2 * iA - 0.5 * H0 * kn + An * (H0 * H0)
                if want_grad:
                    safe = kn if kn > 0 else 1.0
                    fl = 2.0 * mu_b * (0.125 * iA - 0.5 * H0 / safe)
                    glap[i, 0] = fl * l[0]
                    glap[i, 1] = fl * l[1]
                    glap[i, 2] = fl * l[2]
                    garea[i] = 2.0 * mu_b * (-0.0625 * k2 * (iA * iA) + H0 * H0)
        E_b = mu_b / 8.0 * acc if quadratic else 2.0 * mu_b * acc

        if want_grad:
            for c in range(nc):
                y0 = _row(C, c)
                nc_ = nv + c
                for t in range(offsets[c], offsets[c + 1]):
                    a = fan_a[t]
                    b = fan_b[t]
                    y1 = _row(X, a)
                    y2 = _row(X, b)
                    u0 = _sub(y1, y0)
                    u1 = _sub(y2, y1)
                    u2 = _sub(y0, y2)
                    v0 = _sub(y2, y0)
                    v1 = _sub(y0, y1)
                    v2 = _sub(y1, y2)
                    d0 = fan_geo[t, 0]
                    d1 = fan_geo[t, 1]
                    d2 = fan_geo[t, 2]
                    cr = (fan_geo[t, 3], fan_geo[t, 4], fan_geo[t, 5])
                    inv_s = fan_geo[t, 6]
                    k0 = fan_geo[t, 7]
                    k1 = fan_geo[t, 8]
                    k2 = fan_geo[t, 9]
                    sq0 = fan_geo[t, 10]
                    sq1 = fan_geo[t, 11]
                    sq2 = fan_geo[t, 12]
                    # Laplacian backward, corners (j, j1, j2) = (0,1,2), (1,2,0), (2,0,1)
                    dc2, dc1, gu, gv = _lap_corner_backward(_row(glap, nc_), u0, v0, k1, k2)
                    gc0 = 0.0
                    gc1 = dc1
                    gc2 = dc2
                    gy1 = gu
                    gy2 = gv
                    gy0 = _scale(_add(gu, gv), -1.0)
                    dc0, dc2, gu, gv = _lap_corner_backward(_row(glap, a), u1, v1, k2, k0)
                    gc0 += dc0
                    gc2 += dc2
                    gy2 = _add(gy2, gu)
                    gy0 = _add(gy0, gv)
                    gy1 = _sub(gy1, _add(gu, gv))
                    dc1, dc0, gu, gv = _lap_corner_backward(_row(glap, b), u2, v2, k0, k1)
                    gc1 += dc1
                    gc0 += dc0
                    gy0 = _add(gy0, gu)
                    gy1 = _add(gy1, gv)
                    gy2 = _sub(gy2, _add(gu, gv))
                    # mixed / barycentric area backward
                    ga0 = garea[nc_]
                    ga1 = garea[a]
                    ga2 = garea[b]
                    gs = 0.0
                    gq0 = 0.0
                    gq1 = 0.0
                    gq2 = 0.0
                    if barycentric:
                        gs += (ga0 + ga1 + ga2) * SIXTH
                    else:
                        case = _obtuse_case(d0, d1, d2)
                        if case == 0:
                            # corner 0: (j1, j2) = (1, 2)
                            g = ga0 / 8.0
                            gq2 += g * k2
                            gc2 += g * sq2
                            gq1 += g * k1
                            gc1 += g * sq1
                            # corner 1: (j1, j2) = (2, 0)
                            g = ga1 / 8.0
                            gq0 += g * k0
                            gc0 += g * sq0
                            gq2 += g * k2
                            gc2 += g * sq2
                            # corner 2: (j1, j2) = (0, 1)
                            g = ga2 / 8.0
                            gq1 += g * k1
                            gc1 += g * sq1
                            gq0 += g * k0
                            gc0 += g * sq0
                        else:
                            gs += ga0 * (0.5 if case == 1 else 0.25) * 0.5
                            gs += ga1 * (0.5 if case == 2 else 0.25) * 0.5
                            gs += ga2 * (0.5 if case == 3 else 0.25) * 0.5
                    # cot_j = dots_j / s
                    gd0 = gc0 * inv_s
                    gd1 = gc1 * inv_s
                    gd2 = gc2 * inv_s
                    gs -= (gc0 * d0 + gc1 * d1 + gc2 * d2) * (inv_s * inv_s)
                    # dots_j = u_j . v_j and sq_j = |u_j1|^2 = |y_j2 - y_j1|^2
                    gu = _scale(v0, gd0)
                    gv = _scale(u0, gd0)
                    gy1 = _add(gy1, gu)
                    gy2 = _add(gy2, gv)
                    gy0 = _sub(gy0, _add(gu, gv))
                    e = _scale(u1, 2.0 * gq0)
                    gy2 = _add(gy2, e)
                    gy1 = _sub(gy1, e)
                    gu = _scale(v1, gd1)
                    gv = _scale(u1, gd1)
                    gy2 = _add(gy2, gu)
                    gy0 = _add(gy0, gv)
                    gy1 = _sub(gy1, _add(gu, gv))
                    e = _scale(u2, 2.0 * gq1)
                    gy0 = _add(gy0, e)
                    gy2 = _sub(gy2, e)
                    gu = _scale(v2, gd2)
                    gv = _scale(u2, gd2)
                    gy0 = _add(gy0, gu)
                    gy1 = _add(gy1, gv)
                    gy2 = _sub(gy2, _add(gu, gv))
                    e = _scale(u0, 2.0 * gq2)
                    gy1 = _add(gy1, e)
                    gy0 = _sub(gy0, e)
                    # s = |u0 x v0|
                    gcr = _scale(cr, gs * inv_s)
                    gu = _cross(v0, gcr)
                    gv = _cross(gcr, u0)
                    gy1 = _add(gy1, gu)
                    gy2 = _add(gy2, gv)
                    gy0 = _sub(gy0, _add(gu, gv))
                    _scatter(gX, a, gy1)
                    _scatter(gX, b, gy2)
                    _scatter(gC, c, gy0)

    # -----------------------------------------------------------------------------------
    # Pass 4: centroid backward (and the vector-area part of the elastic backward)
    # -----------------------------------------------------------------------------------
    if want_grad:
        for c in range(nc):
            t0 = offsets[c]
            t1 = offsets[c + 1]
            ns = t1 - t0
            m = _row(mean, c)
            cc = _row(C, c)
            inv_W = 1.0 / Wtot[c]
            g = _row(gC, c)
            gN = _row(gNc, c)
            gm = zero3
            for t in range(t0, t1):
                a = fan_a[t]
                b = fan_b[t]
                xa = _row(X, a)
                xb = _row(X, b)
                e1 = _sub(xa, m)
                e2 = _sub(xb, m)
                cr = (tri_cr[t, 0], tri_cr[t, 1], tri_cr[t, 2])
                crn = tri_cr[t, 3]
                inv_crn = tri_cr[t, 4]
                mid = _add(_add(m, xa), xb)
                mid = _scale(mid, THIRD)
                gw = _dot(g, _sub(mid, cc)) * inv_W
                gmid = _scale(_scale(g, 0.5 * crn * inv_W), THIRD)
                gcr = _scale(cr, 0.5 * gw * inv_crn)
                ge1 = _cross(e2, gcr)
                ge2 = _cross(gcr, e1)
                _scatter(gX, a, _add(_add(ge1, gmid), _cross(xb, gN)))
                _scatter(gX, b, _add(_add(ge2, gmid), _cross(gN, xa)))
                gm = _add(gm, _add(_scale(_add(ge1, ge2), -1.0), gmid))
            gm = _scale(gm, 1.0 / ns)
            for t in range(t0, t1):
                _scatter(gX, fan_a[t], gm)

    scalars = np.empty(6)
    scalars[0] = E_el
    scalars[1] = E_b
    scalars[2] = -pressure * V if want_volume else 0.0
    scalars[3] = V if want_volume else 0.0
    scalars[4] = np.inf if inverted else E_bar
    scalars[5] = 1.0 if inverted else 0.0
    return scalars, cell_e, gX


_NO_TENSOR = np.zeros((0, 3, 3))
_NO_NORMAL = np.zeros((0, 3))
_NO_COAXIAL = np.zeros((0, 2))


def _arguments(model, topo, rest_shape):
    """The kernel's arguments after ``X`` and before the barrier's, checked and converted."""
    code = MIXED_AREA_CODES.get(model.mixed_area)
    if code is None:
        if model.mu_b != 0:
            raise ValueError(f"mixed_area must be 'meyer' or 'barycentric', got {model.mixed_area!r}")
        code = 0
    tensor = getattr(rest_shape, "tensor", None)
    if tensor is not None:
        material = True
        rest = _NO_COAXIAL
        tensor = np.ascontiguousarray(tensor, dtype=np.float64)
        normal = np.ascontiguousarray(rest_shape.normal, dtype=np.float64)
    else:
        material = False
        rest = np.ascontiguousarray(rest_shape, dtype=np.float64)
        tensor, normal = _NO_TENSOR, _NO_NORMAL
    return (topo.offsets, topo.fan_a, topo.fan_b, rest, material, tensor, normal,
            float(model.mu), float(model.lam), float(model.mu_b), float(model.pressure),
            float(model.H0), code == 1, float(model.gap_smoothing))


def evaluate(model, X, topo, rest_shape, grad=True):
    """Run the kernel for an :class:`~simulator.energy.EnergyModel` with scalar parameters.

    ``rest_shape`` is the coaxial eigenvalues (n_cells, 2) or a
    :class:`~simulator.energy.RestShape`. Returns ``(elastic, bending, pressure, volume,
    cell_elastic, grad or None, barrier)``, the fields of
    :class:`~simulator.energy.EnergyTerms`.
    """
    want_volume = model.pressure != 0 or not grad
    args = (np.ascontiguousarray(X, dtype=np.float64), *_arguments(model, topo, rest_shape))
    stiffness = float(model.barrier_stiffness)
    scal, cell_e, G = energy_kernel(*args, float(model.barrier_min), stiffness, bool(grad), bool(want_volume))
    if grad and scal[5] != 0.0:
        # A fan triangle is inverted: the barrier is infinite and, as in the NumPy path,
        # contributes nothing to the gradient. Its partial contributions are already mixed
        # into G, so recompute the gradient without it (rare: rejected line-search points).
        G = energy_kernel(*args, float(model.barrier_min), 0.0, True, bool(want_volume))[2]
    return (float(scal[0]), float(scal[1]), float(scal[2]), float(scal[3]), cell_e,
            G if grad else None, float(scal[4]))


def objective(model, topo, rest_shape):
    """``f(X) -> (U, dU/dX)`` with the kernel's other arguments prepared once.

    The same numbers as :func:`evaluate` (``U`` summed in the order of
    :attr:`~simulator.energy.EnergyTerms.total`), without its per-call argument handling (a
    few percent of an evaluation at the paper's size). ``X`` must be a C-contiguous float64
    array (n_vertices, 3).
    """
    args = _arguments(model, topo, rest_shape)
    bmin, stiffness = float(model.barrier_min), float(model.barrier_stiffness)
    want_volume = bool(model.pressure != 0)

    def f(X):
        scal, _, G = energy_kernel(X, *args, bmin, stiffness, True, want_volume)
        if scal[5] != 0.0:   # an inverted fan triangle: see evaluate
            G = energy_kernel(X, *args, bmin, 0.0, True, want_volume)[2]
        return float(scal[0]) + float(scal[1]) + float(scal[2]) + float(scal[4]), G

    return f
