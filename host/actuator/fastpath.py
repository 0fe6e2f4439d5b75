"""Compiled per-sample commutation for 3D look-up tables (numba).

The same arithmetic as ``LookupTables._columns`` and ``currents`` with
trilinear tables, coil by coil in one compiled loop instead of about forty
numpy calls on 99-element arrays, whose call overhead dominated the
per-sample time. ``tests/actuator/test_fastpath.py`` holds it to the numpy
path.
"""

import numpy as np
from numba import njit

from .coupling import rotation_matrix


@njit(cache=True)
def columns_3d(pose, centres, com_m, centre, start, a_in, a_out, m, inv_tau, inv_h,
               off, ncol, nrow2, ncol2, swap_off, layer_size, layers, cover, gap0, ginv,
               quad, signs):
    """``K^T`` (n, 6) at ``pose`` from 3D tables."""
    R = rotation_matrix(pose[3], pose[4], pose[5])
    n = centres.shape[0]
    out = np.empty((n, 6))
    rw = np.empty(3)
    cm = np.empty(3)
    w = np.empty(4)
    val = np.empty(6)
    kfw = np.empty(3)
    for k in range(n):
        for i in range(3):
            rw[i] = centres[k, i] - (pose[i] + com_m[i])
        for j in range(3):
            cm[j] = rw[0] * R[0, j] + rw[1] * R[1, j] + rw[2] * R[2, j] + com_m[j]
        u = cm[0] - centre[0]
        v = cm[1] - centre[1]
        au, av = abs(u), abs(v)
        sw = av > au
        uf, vf = max(au, av), min(au, av)
        pu = (uf - start) * inv_tau
        pv = (vf - start) * inv_tau
        ku, kv = int(pu), int(pv)
        inner = uf < a_in
        corner = vf >= a_in
        region = (2 + int(corner) - int(inner)) * int(uf < a_out)
        cu = (uf - a_in) * inv_h
        r = (pu - ku) * m if inner else cu
        q = (vf - a_in) * inv_h if corner else (pv - kv) * m
        nc = ncol[region]
        ii = min(int(r), nrow2[region])
        jj = min(int(q), ncol2[region])
        t = r - ii
        s = q - jj
        ts = t * s
        w[3] = ts
        w[1] = s - ts
        w[2] = t - ts
        w[0] = 1 - s - w[2]
        base = off[region] + ii * nc + jj + int(sw) * swap_off
        gl = (-cm[2] - cover - gap0) * ginv
        gl = min(max(gl, 0.0), layers - 1 - 1e-9)
        li = int(gl)
        lam = gl - li
        base += li * layer_size
        for c in range(6):
            acc = 0.0
            for q4 in range(4):
                acc += w[q4] * (quad[base, 6 * q4 + c] + lam * quad[base, 24 + 6 * q4 + c])
            val[c] = acc
        par = ((kv * int(not corner)) + (ku * int(inner))) & 1
        code = int(u < 0) + 2 * int(v < 0) + 4 * int(sw) + 8 * par
        for c in range(6):
            val[c] *= signs[code, c]
        for i in range(3):
            kfw[i] = val[0] * R[i, 0] + val[1] * R[i, 1] + val[2] * R[i, 2]
            out[k, i] = kfw[i]
        for i in range(3):
            out[k, 3 + i] = val[3] * R[i, 0] + val[4] * R[i, 1] + val[5] * R[i, 2]
        out[k, 3] += rw[1] * kfw[2] - rw[2] * kfw[1]
        out[k, 4] += rw[2] * kfw[0] - rw[0] * kfw[2]
        out[k, 5] += rw[0] * kfw[1] - rw[1] * kfw[0]
    return out


@njit(cache=True)
def currents_from_columns(Kt, wrench):
    """``Kt (Kt^T Kt)^-1 wrench``: the pseudo-inverse (eq. 2.34), by Cholesky."""
    A = Kt.T @ Kt
    L = np.linalg.cholesky(A)
    y = np.empty(6)
    for i in range(6):  # L y = w
        acc = wrench[i]
        for j in range(i):
            acc -= L[i, j] * y[j]
        y[i] = acc / L[i, i]
    x = np.empty(6)
    for i in range(5, -1, -1):  # L^T x = y
        acc = y[i]
        for j in range(i + 1, 6):
            acc -= L[j, i] * x[j]
        x[i] = acc / L[i, i]
    return Kt @ x
