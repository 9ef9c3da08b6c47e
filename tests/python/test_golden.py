# The golden values of an independent implementation of the spec (../shared/golden, or the copy
# of its synthetic case in tests/data), through the package.
import numpy as np

import driftflow
from conftest import SHARED, SOURCE


def golden_dir():
    d = SHARED / "golden"
    return d if (d / "synthetic_ar1.csv").exists() else SOURCE / "tests" / "data"


def column(path, name):
    header = path.read_text().split("\n", 1)[0].split(",")
    return np.loadtxt(path, delimiter=",", skiprows=1, usecols=header.index(name), ndmin=1)


def test_the_paper_mode_gives_the_golden_outputs():
    d = golden_dir()
    x = column(d / "synthetic_ar1.csv", "x")
    rows = column(d / "akf_paper_synthetic_ar1.csv", "row").astype(int)
    golden = column(d / "akf_paper_synthetic_ar1.csv", "akf_psr_paper")
    c = driftflow.Compensator(n_min=2000, n_max=2000, tau=5, m=2, l=6, transition="paper",
                              adaptive="none", clip_apply="stream")
    y = c.push_many(x)[rows]
    assert len(golden) > 100
    assert np.max(np.abs(y - golden)) <= 1e-9


def test_the_ar1_baseline_gives_the_golden_outputs():
    d = golden_dir()
    x = column(d / "synthetic_ar1.csv", "x")
    rows = column(d / "akf_paper_synthetic_ar1.csv", "row").astype(int)
    golden = column(d / "akf_paper_synthetic_ar1.csv", "ar1_kf")
    c = driftflow.Compensator(method="ar1_kf", n_min=2000)
    y = c.push_many(x)[rows]
    assert np.max(np.abs(y - golden)) <= 1e-9


def test_estimate_gives_the_golden_c_c_curves_and_choice():
    d = golden_dir()
    x = column(d / "synthetic_ar1.csv", "x")
    choice = __import__("json").loads((d / "cc_synthetic_ar1_choice.json").read_text())
    got = driftflow.estimate(x, n_min=choice["n_min"], t_max=choice["t_max"])
    assert (got["tau"], got["tau_w"], got["m"], got["m_unclamped"]) == (
        choice["tau"], choice["tau_w"], choice["m"], choice["m_unclamped"])
    assert got["tau_localmin_ds"] == choice["tau_localmin_dS"]
    assert got["tau_zero_s"] == choice["tau_zero_S"]
    for name in ("s_bar", "ds_bar", "s_cor"):
        ref = column(d / "cc_synthetic_ar1_curves.csv", name)
        assert np.allclose(got[name], ref, rtol=1e-9, atol=1e-12), name
