# driftflow.estimate, allan, run and stages against the commands of the same name.
import json
import warnings

import numpy as np
import pytest

import driftflow
from conftest import MPU, SOURCE, cli, cli_json, read_columns, shared_file

TIMING = {"seconds", "threads"}


def test_estimate_equals_the_cli(mpu):
    ref = cli_json("estimate", MPU, "--column", "gx_lsb", "--json", "--t-max", 100)
    got = driftflow.estimate(mpu["gx_lsb"], column="gx_lsb", t_max=100)
    ref.pop("file")
    assert {k: v for k, v in got.items() if k not in TIMING} == {
        k: v for k, v in ref.items() if k not in TIMING}


def test_estimate_lowers_the_default_t_max_with_a_warning(mpu):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        got = driftflow.estimate(mpu["gx_lsb"], n_min=700)
    assert got["t_max"] == 100 and "t_max 100 from n_min 700" in str(w[0].message)


def test_estimate_errors(mpu):
    with pytest.raises(driftflow.ArgumentError, match="t_max 150 leaves 4 points per subseries"):
        driftflow.estimate(mpu["gx_lsb"], n_min=700, t_max=150)
    with pytest.raises(driftflow.ArgumentError, match="nearest is k_sigma"):
        driftflow.estimate(mpu["gx_lsb"], k_sigm=3)
    with pytest.raises(driftflow.DataError, match="fewer than n_min 5000"):
        driftflow.estimate(mpu["gx_lsb"][:100])
    with pytest.raises(driftflow.DataError, match="the prior window is constant"):
        driftflow.estimate(np.ones(6000))


def test_allan_equals_the_cli(mpu, tmp_path):
    cli("allan", MPU, "--columns", "gx_lsb,gy_lsb", "--scale", 131, "--quiet",
        "--json", tmp_path / "a.json")
    ref = json.loads((tmp_path / "a.json").read_text())
    # The tool's rate is the time column's (the median step), 1 / 0.0100000000000000009 Hz.
    rate = ref["gx_lsb"]["rate_hz"]
    x = np.column_stack([mpu["gx_lsb"], mpu["gy_lsb"]])
    got = driftflow.allan(x, rate, columns=["gx_lsb", "gy_lsb"], scale=131)
    assert got == ref
    one = driftflow.allan(mpu["gx_lsb"], rate, columns=["gx_lsb"], scale=131)
    assert one == ref["gx_lsb"]
    assert one["noise"]["arw_N"]["value"] > 0


def test_allan_on_a_real_recording_of_the_shared_set(tmp_path):
    path = shared_file("euroc_mh01_adis16448/euroc_mh01_imu0_gyro.csv")
    cli("allan", path, "--columns", "gz_rads", "--quiet", "--json", tmp_path / "a.json")
    ref = json.loads((tmp_path / "a.json").read_text())["gz_rads"]
    data = read_columns(path)
    got = driftflow.allan(data["gz_rads"], ref["rate_hz"], columns=["gz_rads"])
    assert got == ref


def test_allan_errors(mpu):
    with pytest.raises(driftflow.ArgumentError, match="taus weekly: octave, decade"):
        driftflow.allan(mpu["gx_lsb"], 100, taus="weekly")
    with pytest.raises(driftflow.ArgumentError, match="rate_hz"):
        driftflow.allan(mpu["gx_lsb"], 0)
    x = mpu["gx_lsb"].copy()
    x[3] = np.nan
    with pytest.raises(driftflow.DataError, match="sample 3 is not a finite number"):
        driftflow.allan(x, 100)
    # No samples: once a message naming the library's options (expected_samples).
    with pytest.raises(driftflow.ArgumentError, match="^allan: values holds no sample$"):
        driftflow.allan(np.array([]), 100)
    # max_tau given must be a bound (0 once meant none), and one a cluster time can keep.
    with pytest.raises(driftflow.ArgumentError, match="max_tau = 0 must be a positive number"):
        driftflow.allan(mpu["gx_lsb"], 100, max_tau=0)
    with pytest.raises(driftflow.ArgumentError, match="shorter than one sample period, 0.01 s"):
        driftflow.allan(mpu["gx_lsb"], 100, max_tau=0.001)


def test_one_text_where_a_list_is_taken_is_a_list_of_one(tmp_path):
    # set="prior=4000" was once split into its characters ("--set p: expected key.path=value").
    a = driftflow.run(SOURCE / "pipelines" / "mpu6050_paper.yaml", set="prior=4000",
                      out=tmp_path, threads=2)
    assert a["lanes"]["mpu0.gx_lsb"]["n_prior"] == 4000
    with pytest.raises(driftflow.ArgumentError, match="set: expected texts, not int"):
        driftflow.run(SOURCE / "pipelines" / "mpu6050_paper.yaml", set=[1], out=tmp_path)


def test_run_returns_the_report_it_writes(tmp_path):
    report = driftflow.run(SOURCE / "pipelines" / "mpu6050_paper.yaml", out=tmp_path, threads=2)
    written = json.loads((tmp_path / "out" / "mpu6050-paper" / "report.json").read_text())
    assert report == written and report["status"] == "complete"
    cli("run", SOURCE / "pipelines" / "mpu6050_paper.yaml", "--out", tmp_path / "cli", "--quiet")
    for name in ["mpu0.csv"]:
        a = (tmp_path / "out" / "mpu6050-paper" / name).read_bytes()
        b = (tmp_path / "cli" / "out" / "mpu6050-paper" / name).read_bytes()
        assert a == b


def test_run_takes_sets_and_yaml_text(tmp_path):
    text = (SOURCE / "pipelines" / "mpu6050_paper.yaml").read_text().replace(
        "data/mpu6050_static_test.csv", str(MPU))
    report = driftflow.run(text, set=["prior=3000"], out=tmp_path)
    assert report["n_min"] == 3000


def test_run_error_a_pipeline_that_does_not_validate_lists_every_problem(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("pipeline: p\nprior: 10\nsources: []\nsinks: [{type: csv, pth: x}]\n")
    status, _, err = cli("run", bad, check=False)
    with pytest.raises(driftflow.ArgumentError) as e:
        driftflow.run(bad)
    assert status == 2
    lines = [l.removeprefix("driftflow: error: ") for l in err.strip().split("\n")]
    assert str(e.value).split("\n") == lines and len(lines) >= 2


def test_run_error_a_missing_file_is_io(tmp_path):
    with pytest.raises(driftflow.IOError, match="cannot open"):
        driftflow.run(tmp_path / "none.yaml")
    text = "pipeline: p\nsources: [{type: file, path: %s}]\nsinks: [{type: csv, path: o.csv}]\n"
    with pytest.raises(driftflow.IOError, match="cannot open"):
        driftflow.run(text % (tmp_path / "none.csv"), out=tmp_path)


def test_run_error_bad_data_carries_the_report_of_what_was_written(tmp_path):
    lines = MPU.read_text().split("\n")
    lines[7001] = "70.00,x,1,2"
    data = tmp_path / "bad.csv"
    data.write_text("\n".join(lines))
    text = (f"pipeline: p\nsources: [{{type: file, path: {data}, bad_rows: fail}}]\n"
            "sinks: [{type: csv, path: o.csv}, {type: report, path: r}]\n")
    with pytest.raises(driftflow.DataError) as e:
        driftflow.run(text, out=tmp_path)
    assert str(e.value) == f"{data}:7002:7: column 'gx_lsb': 'x' is not a number (bad_rows: fail)"
    assert e.value.report["status"] == "failed"


def test_stages_equal_the_cli():
    assert driftflow.stages() == cli_json("stages", "--json")
    akf = next(s for s in driftflow.stages() if s["name"] == "akf")
    assert akf["kind"] == "stage" and akf["rules"]
    n_min = next(p for s in driftflow.stages() for p in s["params"] if p["name"] == "n_max")
    assert n_min["type"] == "integer" and n_min["auto"]


def test_help_shows_docstrings():
    for f in (driftflow.filter, driftflow.estimate, driftflow.allan, driftflow.run,
              driftflow.stages, driftflow.Compensator, driftflow.Compensator.push_many):
        assert f.__doc__ and len(f.__doc__) > 60, f
    assert driftflow.__version__ == cli("--version")[1].strip()
