#!/usr/bin/env python3
"""CPU µs per particle-update from an spmhd `timesteps.txt`, in all and by phase, split by the
fraction of particles a step updated.

    python3 tools/timesteps.py RUN/timesteps.txt [--n-gas N] [--t-min T0] [--t-max T1]

Cost = wall × threads / updates over the selected steps (SWIFT's figure of merit); the thread
count comes from the file's header. Rows with t in (T0, T1] are used. N (the gas particle
count; default: the largest update count in the file, i.e. an all-active step) sets the
active-fraction classes.
"""
import argparse
import numpy as np

ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("path")
ap.add_argument("--n-gas", type=float)
ap.add_argument("--t-min", type=float, default=-np.inf)
ap.add_argument("--t-max", type=float, default=np.inf)
a = ap.parse_args()

header = [l for l in open(a.path) if l.startswith("#")]
threads = int(header[0].split(" on ")[1].split()[0])
cols = header[-1][1:].split()
# A run that is still going may have a partly written last line: keep complete rows only.
rows = [l.split() for l in open(a.path) if not l.startswith("#")]
d = np.array([r for r in rows if len(r) == len(cols)], dtype=float)
d = d[(d[:, cols.index("Time")] > a.t_min) & (d[:, cols.index("Time")] <= a.t_max)]
upd, wall = d[:, cols.index("Updates")], d[:, cols.index("WallClock")]
n_gas = a.n_gas or upd.max()
frac = upd / n_gas
phases = cols[5:]
print(f"{a.path}: {threads} threads, N = {n_gas:.0f}, t in ({a.t_min}, {a.t_max}]")
for name, m in [("all", frac >= 0), ("< 5 %", frac < 0.05), ("5-50 %", (frac >= 0.05) & (frac < 0.5)),
                ("50-99.9 %", (frac >= 0.5) & (frac < 0.999)), ("all active", frac >= 0.999)]:
    if not m.any():
        continue
    u, w = upd[m].sum(), wall[m].sum() * 1e-3
    per = " ".join(f"{p} {d[m, cols.index(p)].sum() * 1e-3 * threads / u * 1e6:.2f}" for p in phases if d[m, cols.index(p)].sum() > 0)
    print(f"{name:>10}: {m.sum():5d} steps, {u:11.0f} updates, {w:8.2f} s, {w * threads / u * 1e6:6.2f} CPU us/update | {per}")
