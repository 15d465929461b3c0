#!/usr/bin/env python3
"""States along the Brio-Wu right fast rarefaction (gamma = 2, B_x = 0.75).

Integrates dW/deps = r_f(W) (the right eigenvector of the primitive 1-D MHD system for the
fastest wave, normalised to d rho = -1) from the right state (0.125, 0, 0, -1, 0.1) with RK2
and prints (rho, v_x, v_y, B_y, P) at the requested densities. A measured plateau that lies on
this curve is a correct simple wave of the wrong strength (docs/validation.md, Brio-Wu,
session 8).

usage: fast_rarefaction.py [rho ...]      (default 0.1170 0.1160 0.1158)
"""
import sys
import numpy as np

GAMMA, BX = 2.0, 0.75


def jacobian(w):
    rho, vx, _vy, by, p = w
    return np.array([
        [vx, rho, 0, 0, 0],
        [0, vx, 0, by / rho, 1 / rho],
        [0, 0, vx, -BX / rho, 0],
        [0, by, -BX, vx, 0],
        [0, GAMMA * p, 0, 0, vx],
    ])


def fast_vector(w):
    vals, vecs = np.linalg.eig(jacobian(w))
    r = vecs[:, np.argmax(vals.real)].real
    return -r / r[0] if r[0] > 0 else r / abs(r[0])


def main():
    targets = sorted((float(a) for a in sys.argv[1:]), reverse=True) or [0.1170, 0.1160, 0.1158]
    w = np.array([0.125, 0.0, 0.0, -1.0, 0.1])
    step = 1e-6
    for t in targets:
        while w[0] - step > t:
            k1 = fast_vector(w)
            w = w + step * fast_vector(w + 0.5 * step * k1)
        w = w + (w[0] - t) * fast_vector(w)
        print("rho %.4f  v_x %.4f  v_y %.4f  B_y %.4f  P %.4f" % tuple(w))


if __name__ == "__main__":
    main()
