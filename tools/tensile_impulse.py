#!/usr/bin/env python3
"""Momentum and energy that the tensile-instability correction injects across a Brio-Wu snapshot.

Recomputes, for every gas particle near the right-going waves of the x = 1.5 interface, the
symmetric divergence (div B)_sym / rho = sum_j m_j (g_i B_i + g_j B_j) . x_ij with
g = W'(r, h)/(rho^2 r) (the force loop's formula, quintic spline in SWIFT's convention, grad-h
factors set to 1), the taper tau(beta) of thesis eq. 2.37 with the local beta, and the
correction's acceleration a = -tau B (div B)_sym / rho (mu_0 = 1). It prints, in bins of
xi = (x - 1.5) / (10 t), the median rho, B_y and rho (div B)_sym and the running sums from the
right of m a_x and m a_y per unit cross-section: the momentum per unit area and time that the
correction adds between the right state and xi. Compare the jump across the slow shock with
what the Rankine-Hugoniot fluxes of the measured states miss (docs/validation.md, Brio-Wu,
session 8). The last column is the running sum of the power m v.a per unit area: the energy
per unit area and time that the correction adds (it is not the gradient of an energy; compare
with the statistics file's dE_tot/dt and with the heat the slow-shock gas holds in excess,
docs/validation.md, Brio-Wu, session 18).

usage: tensile_impulse.py SNAPSHOT.hdf5   (needs h5py, numpy, scipy)
"""
import sys
import h5py
import numpy as np
from scipy.spatial import cKDTree

GAMMA_K = 2.195775            # quintic spline, 3-D: support H = GAMMA_K h
NORM = 27.0 / (120.0 * np.pi)


def dw_dq(q):
    s = 3.0 * q
    a, b, c = (np.clip(v, 0.0, None) for v in (3.0 - s, 2.0 - s, 1.0 - s))
    return -15.0 * (a**4 - 6.0 * b**4 + 15.0 * c**4)


def main(path):
    with h5py.File(path, "r") as f:
        g, hdr = f["PartType0"], f["Header"].attrs
        t, box = float(hdr["Time"][0]), np.asarray(hdr["BoxSize"], dtype=float)
        x, b, v = g["Coordinates"][:], g["MagneticFluxDensities"][:], g["Velocities"][:]
        rho, p, h, m = g["Densities"][:], g["Pressures"][:], g["SmoothingLengths"][:], g["Masses"][:]
    support = GAMMA_K * h
    scale = t / 0.1
    sel = np.where(np.abs(x[:, 0] - 1.5 - 0.1 * scale) < 0.32 * scale)[0]
    tree = cKDTree(x, boxsize=box)
    div = np.zeros(len(sel))
    for k, i in enumerate(sel):
        js = np.array(tree.query_ball_point(x[i], support.max()))
        d = x[i] - x[js]
        d -= box * np.round(d / box)
        r = np.linalg.norm(d, axis=1)
        ok = (r > 0) & ((r < support[i]) | (r < support[js]))
        js, d, r = js[ok], d[ok], r[ok]
        qi, qj = r / support[i], r / support[js]
        gi = np.where(qi < 1, NORM / support[i] ** 4 * dw_dq(np.minimum(qi, 1)), 0) / (rho[i] ** 2 * r)
        gj = np.where(qj < 1, NORM / support[js] ** 4 * dw_dq(np.minimum(qj, 1)), 0) / (rho[js] ** 2 * r)
        div[k] = np.sum(m[js] * (gi * (d @ b[i]) + gj * np.einsum("ij,ij->i", d, b[js])))
    beta = 2.0 * p[sel] / np.sum(b[sel] ** 2, axis=1)
    tau = np.clip((10.0 - beta) / 8.0, 0.0, 1.0)
    acc = -(b[sel].T * (tau * div)).T
    area = box[1] * box[2]
    xi = (x[sel, 0] - 1.5) / scale
    print(f"t = {t}: bins of xi, running sums from the right of m a / area (x, y)")
    cx = cy = ce = 0.0
    power = np.einsum("ij,ij->i", v[sel], acc) * m[sel]
    edges = np.arange(0.40, -0.215, -0.01)
    for hi, lo in zip(edges[:-1], edges[1:]):
        k = (xi >= lo) & (xi < hi)
        if not k.any():
            continue
        cx += np.sum(m[sel][k] * acc[k, 0]) / area
        cy += np.sum(m[sel][k] * acc[k, 1]) / area
        ce += np.sum(power[k]) / area
        print("%6.3f  rho %.4f  B_y %+.4f  rho(divB)_sym %+10.3e  sum x %+9.2e  sum y %+9.2e  sum m v.a %+9.2e"
              % (lo, np.median(rho[sel][k]), np.median(b[sel][k, 1]), np.median(rho[sel][k] * div[k]), cx, cy, ce))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
