"""Feeds the golden synthetic series through the installed package's driftflow.Compensator in
the paper's mode and compares every output with the golden values of an independent
implementation, as cxx_app/main.cpp does in C++.

    python3 golden_check.py INPUT.csv GOLDEN.csv    (synthetic_ar1.csv, akf_paper_synthetic_ar1.csv)

Exit status 0 when every output is within 1e-9 of the golden value.
"""
import sys

import numpy as np

import driftflow


def column(path, name):
    with open(path) as f:
        header = f.readline().strip().split(",")
    return np.loadtxt(path, delimiter=",", skiprows=1, usecols=header.index(name), ndmin=1)


x = column(sys.argv[1], "x")
rows = column(sys.argv[2], "row").astype(int)
golden = column(sys.argv[2], "akf_psr_paper")
# The golden case: n_min = n_max = 2000, tau 5, m 2, l 6, clip applied to the stream.
c = driftflow.Compensator(n_min=2000, n_max=2000, tau=5, m=2, l=6, transition="paper",
                          adaptive="none", clip_apply="stream")
y = c.push_many(x)[rows]
worst = float(np.max(np.abs(y - golden)))
print(f"driftflow {driftflow.__version__} from {driftflow.__file__.split('/lib/')[0]}: "
      f"{len(golden)} outputs compared, largest difference {worst:.3g}")
sys.exit(0 if worst <= 1e-9 else 1)
