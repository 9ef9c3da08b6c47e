#!/usr/bin/env python3
"""The same three estimators as `driftflow allan`, vectorised with numpy in float64, for
scripts/allan-bench.sh: the fully overlapping Allan, modified Allan and overlapping Hadamard
deviations at octave cluster sizes up to N / 9, per column of a CSV file. Prints the seconds it
took to read the file and to compute, and the deviations at the largest cluster size.

    python3 scripts/allan_numpy.py FILE.csv COLUMN[,COLUMN...]
"""
import sys
import time

import numpy as np


def deviations(y):
    # The phase in units of the sample period, the first values' mean taken out (as driftflow
    # does: the variances do not change, the phase stays small).
    x = np.concatenate(([0.0], np.cumsum(y - y[:4096].mean())))
    n = len(x)
    out = []
    m = 1
    while len(y) / m >= 9:
        d = x[2 * m:] - 2 * x[m:n - m] + x[:n - 2 * m]
        avar = np.dot(d, d) / (2 * m * m * (n - 2 * m))
        h = x[3 * m:] - 3 * x[2 * m:n - m] + 3 * x[m:n - 2 * m] - x[:n - 3 * m]
        hvar = np.dot(h, h) / (6 * m * m * (n - 3 * m))
        c = np.concatenate(([0.0], np.cumsum(d)))
        w = c[m:] - c[:-m]
        mvar = np.dot(w, w) / (2 * m ** 4 * (n - 3 * m + 1))
        out.append((m, np.sqrt(avar), np.sqrt(mvar), np.sqrt(hvar)))
        m *= 2
    return out


def main():
    path, columns = sys.argv[1], sys.argv[2].split(",")
    t0 = time.perf_counter()
    with open(path) as f:
        header = f.readline().strip().split(",")
    idx = [header.index(c) for c in columns]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=idx, ndmin=2)
    t1 = time.perf_counter()
    last = [deviations(data[:, k])[-1] for k in range(len(columns))]
    t2 = time.perf_counter()
    print(f"numpy: read {t1 - t0:.2f} s, estimators {t2 - t1:.2f} s")
    for c, (m, a, md, h) in zip(columns, last):
        print(f"  {c}: m {m}: adev {a:.6g} mdev {md:.6g} hdev {h:.6g}")


if __name__ == "__main__":
    main()
