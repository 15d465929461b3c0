#!/usr/bin/env python3
"""Entropy of the Brio-Wu gas between the contact and the slow shock, from a run's snapshots.

The discrete Brio-Wu problem has one length, the smoothing length h, so a snapshot at time t of
a run at resolution R is the res-R t/0.1 run at t = 0.1 (docs/validation.md, Brio-Wu,
session 8). One run with many snapshots is therefore a resolution ladder. For every snapshot
this prints, in the self-similar coordinate xi = (x - 1.5) 0.1 / t of the x = 1.5 interface:

  * the median density over the right-of-contact plateau window [0.073, 0.129] (reference
    0.2353), the quantity the validator gates at 2 %;
  * the median entropy function A = P / rho^gamma (gamma = 2) in the part of that window next
    to the contact, [0.073, 0.10], and in the part shocked last, [0.10, 0.129]. The exact
    value is 0.5157 / 0.2353^2 = 9.314 in both; the gas entering the slow shock has
    0.0876 / 0.1170^2 = 6.40.
  * the median pressure over the window (0.5157).

An excess of A in the late part that does not fall with the effective resolution is an error of
the slow shock's entropy jump, not of the start-up at the contact.

usage: bw_entropy.py SNAPSHOT_DIR RESOLUTION   (needs h5py, numpy)
"""
import glob
import sys

import h5py
import numpy as np

A_EXACT = 0.5157 / 0.2353**2
RHO_EXACT = 0.2353


def main(snapdir, res):
    print(f"exact: rho {RHO_EXACT}, A {A_EXACT:.3f}, P 0.5157")
    print("   t   eff.res  rho[0.073,0.129]       A[0.073,0.10]  A[0.10,0.129]  P[0.073,0.129]")
    for path in sorted(glob.glob(snapdir + "/**/*.hdf5", recursive=True)):
        with h5py.File(path, "r") as f:
            t = float(np.ravel(f["Header"].attrs["Time"])[0])
            g = f["PartType0"]
            x, rho, p = g["Coordinates"][:, 0] - 1.5, g["Densities"][:], g["Pressures"][:]
        if t <= 0.0:
            continue
        xi = x * 0.1 / t
        a = p / rho**2

        def med(q, lo, hi):
            s = (xi > lo) & (xi < hi)
            return np.median(q[s]) if s.any() else np.nan

        r = med(rho, 0.073, 0.129)
        print(f"{t:6.4f} {res * t / 0.1:6.0f}   {r:.4f} ({100 * (r / RHO_EXACT - 1):+5.1f} %)"
              f"   {med(a, 0.073, 0.10):7.2f}       {med(a, 0.10, 0.129):7.2f}       {med(p, 0.073, 0.129):.4f}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], float(sys.argv[2]))
