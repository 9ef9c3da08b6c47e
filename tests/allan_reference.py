#!/usr/bin/env python3
"""An independent computation of the Allan estimators, for tests/test_allan.cpp.

Reads one column of a CSV file, divides it by SCALE and computes, at each cluster size m given,
the fully overlapping Allan, modified Allan and overlapping Hadamard deviations straight from
their definitions (NIST SP 1065, eqs. 10, 14 and 18) with numpy in extended precision
(np.longdouble): the phase x is the cumulative sum of the rates (x_0 = 0), every offset is
used, and the modified deviation's inner sums are sums of the second differences over each
window of m (a running sum of them), not the third difference of a double sum that the C++
code uses. Prints JSON: {"m": [...], "tau_s": [...], "adev": [...], "mdev": [...], "hdev": [...]}.

    python3 tests/allan_reference.py FILE.csv COLUMN SCALE RATE_HZ M1,M2,...
"""
import csv
import json
import sys

import numpy as np


def main():
    path, column, scale, rate = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
    ms = [int(v) for v in sys.argv[5].split(",")]
    with open(path, newline="") as f:
        y = np.array([float(r[column]) for r in csv.DictReader(f)], dtype=np.longdouble)
    y /= np.longdouble(scale)
    tau0 = np.longdouble(1) / np.longdouble(rate)
    x = np.concatenate((np.zeros(1, dtype=np.longdouble), np.cumsum(y) * tau0))
    n = len(x)  # phase points
    out = {"m": ms, "tau_s": [], "adev": [], "mdev": [], "hdev": []}
    for m in ms:
        tau = m * tau0
        d = x[2 * m:] - 2 * x[m:n - m] + x[:n - 2 * m]  # n - 2m second differences
        avar = np.sum(d * d) / (2 * tau * tau * (n - 2 * m))
        h = x[3 * m:] - 3 * x[2 * m:n - m] + 3 * x[m:n - 2 * m] - x[:n - 3 * m]
        hvar = np.sum(h * h) / (6 * tau * tau * (n - 3 * m))
        c = np.concatenate((np.zeros(1, dtype=np.longdouble), np.cumsum(d)))
        w = c[m:] - c[:-m]  # the sums over each window of m second differences: n - 3m + 1
        mvar = np.sum(w * w) / (2 * m * m * tau * tau * (n - 3 * m + 1))
        out["tau_s"].append(float(tau))
        for key, v in (("adev", avar), ("mdev", mvar), ("hdev", hvar)):
            out[key].append(float(np.sqrt(v)))
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
