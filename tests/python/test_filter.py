# driftflow.filter: the pipeline of `driftflow filter` on arrays.
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import driftflow
from conftest import MPU, cli, read_columns, shared_file

# Figures that say where or when, not what was computed.
PLACE = {"seconds", "device", "lane"}


def figures(lane):
    return {k: v for k, v in lane.items() if k not in PLACE}


def cli_filter(path, columns, out_dir, *flags):
    cli("filter", path, "--columns", ",".join(columns), "--output", out_dir / "o.csv",
        "--report", out_dir / "r.json", "--quiet", *flags)
    return read_columns(out_dir / "o.csv"), json.loads((out_dir / "r.json").read_text())


def test_one_column_equals_the_cli_bit_for_bit(mpu, tmp_path):
    out, ref = cli_filter(MPU, ["gx_lsb"], tmp_path)
    y, report = driftflow.filter(mpu["gx_lsb"], columns=["gx_lsb"], time=mpu["t_s"])
    assert y.shape == mpu["gx_lsb"].shape
    assert np.array_equal(y, out["gx_lsb_comp"])
    assert figures(report) == figures(ref["gx_lsb"])
    assert report["tau"] >= 1 and report["allan"]


def test_the_paper_mode_equals_the_cli(mpu, tmp_path):
    flags = ["--transition", "paper", "--adaptive", "none", "--clip-apply", "stream"]
    out, ref = cli_filter(MPU, ["gy_lsb"], tmp_path, *flags)
    y, report = driftflow.filter(mpu["gy_lsb"], columns=["gy_lsb"], time=mpu["t_s"],
                                 transition="paper", adaptive="none", clip_apply="stream")
    assert np.array_equal(y, out["gy_lsb_comp"])
    assert figures(report) == figures(ref["gy_lsb"])


def test_a_real_recording_of_the_shared_set_equals_the_cli(tmp_path):
    path = shared_file("memsense_ansfl_rapidgyrocal/memsense_test_rec00.csv")
    data = read_columns(path)
    out, ref = cli_filter(path, ["ch0_dps"], tmp_path, "--time", "t_s")
    y, report = driftflow.filter(data["ch0_dps"], columns=["ch0_dps"], time=data["t_s"])
    assert np.array_equal(y, out["ch0_dps_comp"], equal_nan=True)
    assert figures(report) == figures(ref["ch0_dps"])


def test_a_2d_call_equals_separate_calls(mpu):
    cols = ["gx_lsb", "gy_lsb", "gz_lsb"]
    x = np.column_stack([mpu[c] for c in cols])
    y, report = driftflow.filter(x, columns=cols, rate=100, threads=2)
    assert y.shape == x.shape and set(report) == set(cols)
    for k, c in enumerate(cols):
        y1, r1 = driftflow.filter(mpu[c], columns=[c], rate=100)
        assert np.array_equal(y[:, k], y1)
        assert figures(report[c]) == figures(r1)


def test_a_fortran_ordered_array_is_read_in_place_and_gives_the_same(mpu):
    x = np.asfortranarray(np.column_stack([mpu["gx_lsb"], mpu["gy_lsb"]]))
    y, _ = driftflow.filter(x)
    y0, _ = driftflow.filter(np.ascontiguousarray(x))
    assert np.array_equal(y, y0)


def test_bad_rows_after_the_prior_window_follow_bad_rows(mpu):
    x = mpu["gx_lsb"].copy()
    x[6000] = np.nan
    y, report = driftflow.filter(x, bad_rows="predict")
    assert np.isnan(y[6000]) and np.isfinite(y[6001])
    assert report["bad_rows"] == 1 and report["first_bad_rows"] == [6000]
    held, _ = driftflow.filter(x, bad_rows="hold")
    assert held[6000] == held[6000]  # a value: the last good one, compensated
    with pytest.raises(driftflow.DataError, match="row 6000, column 'x': nan"):
        driftflow.filter(x, bad_rows="fail")


def test_error_a_nan_inside_the_prior_window_names_row_and_column(mpu):
    x = mpu["gx_lsb"].copy()
    x[10] = np.inf
    with pytest.raises(driftflow.DataError) as e:
        driftflow.filter(x, columns=["gx"])
    assert "row 10, column 'gx': inf is not a finite number inside the prior window" in str(e.value)
    assert e.value.sample == 10  # as the README says a DataError has it (it was None)
    x = mpu["gx_lsb"].copy()
    x[7000] = np.nan
    with pytest.raises(driftflow.DataError) as e:
        driftflow.filter(x, columns=["gx"], bad_rows="fail")
    assert e.value.sample == 7000


def test_error_too_few_rows_says_what_to_lower(mpu):
    with pytest.raises(driftflow.DataError, match="not more than n_min 5000"):
        driftflow.filter(mpu["gx_lsb"][:4000])


def test_error_no_column_and_time_that_is_not_numbers():
    # (100, 0) once gave an empty result, its 100 rows gone.
    with pytest.raises(driftflow.ArgumentError, match="100 rows of no column"):
        driftflow.filter(np.zeros((100, 0)))
    # A column's name given as the time: once a bare ValueError that named nothing.
    with pytest.raises(driftflow.ArgumentError, match="^time: expected the time stamps"):
        driftflow.filter(np.zeros(6000), time="t_s")
    with pytest.raises(driftflow.ArgumentError, match="^values: not an array of numbers"):
        driftflow.estimate(["a"])
    # Once ": lane values.a exists twice: give each source its own device name".
    with pytest.raises(driftflow.ArgumentError, match="^column a is read twice: name it once$"):
        driftflow.filter(np.zeros((6000, 2)), columns=["a", "a"])


def test_error_arguments():
    with pytest.raises(driftflow.ArgumentError, match="3 dimensions") as e:
        driftflow.filter(np.zeros((2, 2, 2)))
    assert e.value.sample is None and e.value.report is None
    with pytest.raises(driftflow.ArgumentError, match="bad_rows"):
        driftflow.filter(np.zeros(6000), bad_rows="ignore")
    with pytest.raises(driftflow.ArgumentError, match="nearest is n_min"):
        driftflow.filter(np.zeros(6000), n_mn=1)
    with pytest.raises(driftflow.ArgumentError, match="time must be a 1-D array of 6000"):
        driftflow.filter(np.zeros(6000), time=np.zeros(5))


def test_error_a_plot_that_cannot_be_written_is_io(mpu, tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(driftflow.IOError) as e:
        driftflow.filter(mpu["gx_lsb"], plot=tmp_path / "f" / "p.svg")
    assert isinstance(e.value, OSError)


def test_max_rows_returns_the_rows_read(mpu):
    y, report = driftflow.filter(mpu["gx_lsb"], max_rows=7000)
    assert y.shape == (7000,) and report["truncated"] is True


def test_an_unknown_DRIFTFLOW_SIMD_is_an_argument_error():
    # The kernel is chosen once per process, so the bad value goes to a process of its own.
    code = ("import numpy as np, driftflow\n"
            "from conftest import MPU, read_columns\n"
            "x = read_columns(MPU)['gx_lsb']\n"
            "try:\n"
            "    driftflow.filter(x, columns=['gx_lsb'])\n"
            "except driftflow.ArgumentError as e:\n"
            "    print('ArgumentError:', e)\n")
    env = dict(os.environ, DRIFTFLOW_SIMD="avx9")
    env["PYTHONPATH"] = os.pathsep.join([os.path.dirname(__file__), env.get("PYTHONPATH", "")])
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert "ArgumentError:" in p.stdout
    assert "DRIFTFLOW_SIMD is 'avx9': expected avx512vnni, avx512, avx2 or none" in p.stdout


def _scan_kernel_in_a_process_of_its_own(simd):
    code = ("import driftflow\n"
            "try:\n"
            "    print(driftflow.scan_kernel())\n"
            "except driftflow.ArgumentError as e:\n"
            "    print('ArgumentError:', e)\n")
    env = dict(os.environ, DRIFTFLOW_SIMD=simd)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    return p.stdout.strip()


def test_scan_kernel_names_the_kernel_at_most_the_cap():
    order = ["none", "avx2", "avx512", "avx512vnni"]
    best = _scan_kernel_in_a_process_of_its_own("")  # empty: no cap, the widest this CPU runs
    assert best in order
    if not os.environ.get("DRIFTFLOW_SIMD"):
        assert driftflow.scan_kernel() == best
    for cap in order:  # the narrower of the cap and the CPU's widest
        assert _scan_kernel_in_a_process_of_its_own(cap) == order[min(order.index(cap),
                                                                      order.index(best))]
    assert _scan_kernel_in_a_process_of_its_own("avx9").startswith(
        "ArgumentError: DRIFTFLOW_SIMD is 'avx9': expected avx512vnni, avx512, avx2 or none")
