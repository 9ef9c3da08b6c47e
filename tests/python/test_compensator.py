# driftflow.Compensator: options, outputs, errors and memory.
import gc
import math
import os

import numpy as np
import pytest

import driftflow
from conftest import cli, read_columns, MPU


def test_the_defaults_are_the_declarations():
    o = driftflow.Compensator().options
    declared = {p["name"]: p for s in driftflow.stages() for p in s["params"]}
    assert o["adaptive"] == declared["adaptive"]["default"] == "rest_level"
    assert o["k_sigma"] == float(declared["k_sigma"]["default"]) == 3.0
    assert o["t_max"] == int(declared["t_max"]["default"])
    assert o["n_min"] == 5000 and o["method"] == "akf_psr"


def test_push_returns_the_raw_value_in_the_prior_window_then_compensates(mpu):
    x = mpu["gx_lsb"]
    c = driftflow.Compensator(n_min=2000)
    assert not c.ready and c.tau is None and c.q is None
    out = [c.push(v) for v in x[:2000]]
    assert out == list(x[:2000])
    assert c.ready
    assert c.tau >= 1 and 2 <= c.m <= 5 and c.l == 2 * c.m + 2
    y = c.push(x[2000])
    assert math.isfinite(y) and c.samples == 2001


def test_push_many_equals_push_bit_for_bit(mpu):
    x = mpu["gy_lsb"]
    a = driftflow.Compensator(n_min=1000)
    b = driftflow.Compensator(n_min=1000)
    many = a.push_many(x)
    one = np.array([b.push(v) for v in x])
    assert many.dtype == np.float64 and many.shape == x.shape
    assert np.array_equal(many, one)


def test_push_many_takes_other_dtypes_and_strides(mpu):
    x = mpu["gz_lsb"]
    ints = x.astype(np.int32)
    strided = np.repeat(x, 2)[::2]
    assert not strided.flags["C_CONTIGUOUS"]
    ref = driftflow.Compensator(n_min=1000).push_many(x)
    assert np.array_equal(driftflow.Compensator(n_min=1000).push_many(ints), ref)
    assert np.array_equal(driftflow.Compensator(n_min=1000).push_many(strided), ref)


def test_outputs_equal_the_cli_filter_bit_for_bit(mpu, tmp_path):
    # The tool's filter on one column, with the options given the same way.
    cli("filter", MPU, "--columns", "gx_lsb", "--output", tmp_path / "o.csv", "--quiet",
        "--n-min", 3000, "--adaptive", "none", "--transition", "paper")
    ref = read_columns(tmp_path / "o.csv")["gx_lsb_comp"]
    c = driftflow.Compensator(n_min=3000, adaptive="none", transition="paper")
    assert np.array_equal(c.push_many(mpu["gx_lsb"]), ref)


def test_model_says_what_was_fitted(mpu):
    c = driftflow.Compensator(n_min=2000)
    assert c.model() == {"ready": False, "method": "akf_psr", "samples": 0, "nonfinite": 0}
    c.push_many(mpu["gx_lsb"][:2100])
    m = c.model()
    assert (m["tau"], m["m"], m["l"]) == (c.tau, c.m, c.l)
    assert m["q"] == c.q and m["r"] == c.r
    assert m["clip"]["lower"] < m["clip"]["upper"]
    assert m["cc"]["m"] == c.m
    assert "ready: tau=" in repr(c)


def test_the_ar1_baseline_reports_its_fit(mpu):
    c = driftflow.Compensator(method="ar1_kf", n_min=1000)
    c.push_many(mpu["gx_lsb"][:1500])
    m = c.model()
    assert c.tau == 0 and 0 < abs(m["ar1"]["phi"]) < 1
    assert m["q"] == m["ar1"]["w"]


def test_error_an_unknown_option_names_the_nearest():
    with pytest.raises(driftflow.ArgumentError) as e:
        driftflow.Compensator(n_mni=2000)
    assert str(e.value) == "unknown option 'n_mni'; the nearest is n_min"
    assert isinstance(e.value, driftflow.Error) and isinstance(e.value, ValueError)


def test_error_an_option_out_of_range_gives_the_cli_message():
    with pytest.raises(driftflow.ArgumentError) as e:
        driftflow.Compensator(n_min=10)
    status, _, err = cli("filter", MPU, "--columns", "gx_lsb", "--output", "/dev/null",
                         "--n-min", 10, check=False)
    assert status == 2
    assert err == f"driftflow: error: --n-min: {e.value}\n"
    assert str(e.value) == "n_min = 10 is out of range: expected integer in [500, 100000000]"


def test_error_an_option_of_the_wrong_kind():
    with pytest.raises(driftflow.ArgumentError, match="n_min: expected a number or a name"):
        driftflow.Compensator(n_min=[1, 2])
    with pytest.raises(driftflow.ArgumentError) as e:
        driftflow.Compensator(adaptive="sometimes")
    _, _, err = cli("filter", MPU, "--columns", "gx_lsb", "--output", "/dev/null",
                    "--adaptive", "sometimes", check=False)
    # The same words; the rules listed are those registered in each process (this one may
    # have loaded the installed plugins' through driftflow.stages()).
    head = "adaptive: unknown adaptive rule 'sometimes'; the rules are "
    assert str(e.value).startswith(head) and err.startswith(f"driftflow: error: --{head}")


def test_error_rules_between_options_are_checked_at_construction():
    with pytest.raises(driftflow.ArgumentError, match="l = 4 must be greater than m \\+ 1"):
        driftflow.Compensator(m=3, l=4)


def test_error_a_nan_in_the_prior_window_is_data_and_sticks():
    c = driftflow.Compensator(n_min=500)
    with pytest.raises(driftflow.DataError) as e:
        for i in range(500):
            c.push(float("nan") if i == 7 else math.sin(i))
    assert e.value.sample == 7
    with pytest.raises(driftflow.DataError):
        c.push(1.0)


def test_error_a_diverging_filter_is_data_names_its_sample_and_sticks():
    # The shipped walk, on which the local_linear transition diverges (tests/test_rules.cpp).
    walk = read_columns(MPU.parent / "ngimu_short_walk_gyro.csv")["gz_dps"]
    c = driftflow.Compensator(n_min=2000, adaptive="none", transition="local_linear",
                              clip_apply="stream")
    with pytest.raises(driftflow.DataError, match="it diverged") as e:
        c.push_many(walk)
    assert e.value.sample is not None and e.value.sample >= 2000
    with pytest.raises(driftflow.DataError, match="it diverged"):
        c.push(1.0)


def test_error_a_constant_prior_cannot_be_fitted():
    c = driftflow.Compensator(n_min=500)
    with pytest.raises(driftflow.DataError, match="the prior window is constant"):
        c.push_many(np.ones(600))


def test_error_push_many_wants_one_dimension():
    with pytest.raises(driftflow.ArgumentError, match="1-D"):
        driftflow.Compensator().push_many(np.zeros((3, 2)))


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_no_leak_over_1000_compensators(mpu):
    x = mpu["gx_lsb"][:600]

    def churn(n):
        for _ in range(n):
            c = driftflow.Compensator(n_min=500, tau=1, m=2)
            c.push_many(x)
            del c
        gc.collect()

    churn(100)  # the allocator's pools and oneTBB's threads settle
    before = rss_bytes()
    churn(1000)
    grown = rss_bytes() - before
    # A fitted compensator holds its store and model (some 100 kB here): 1,000 leaked ones
    # would be 100 MB.
    assert grown < 8 * 2**20, f"resident memory grew by {grown / 2**20:.1f} MiB"


def test_a_saved_model_loaded_gives_the_outputs_of_the_compensator_that_went_on(mpu, tmp_path):
    x = mpu["gx_lsb"]
    a = driftflow.Compensator(n_min=2000)
    with pytest.raises(driftflow.ArgumentError):
        a.save(str(tmp_path / "early.json"))
    first = a.push_many(x[:2000])
    assert np.array_equal(first, x[:2000])
    a.save(str(tmp_path / "gx.json"), lane="gx")
    rest = a.push_many(x[2000:])
    b = driftflow.Compensator(n_min=2000)
    b.load(str(tmp_path / "gx.json"), lane="gx")
    assert b.ready
    assert np.array_equal(b.push_many(x[2000:]), rest)
    with pytest.raises(driftflow.DataError, match="fitted with other options"):
        driftflow.Compensator(n_min=2000, adaptive="none").load(str(tmp_path / "gx.json"), lane="gx")


def test_save_and_load_take_a_path_and_say_what_is_wrong(mpu, tmp_path):
    x = mpu["gx_lsb"]
    a = driftflow.Compensator(n_min=2000)
    a.push_many(x[:2000])
    a.save(tmp_path / "gx.json")  # a pathlib.Path (once a TypeError)
    b = driftflow.Compensator(n_min=2000)
    b.load(tmp_path / "gx.json")
    with pytest.raises(driftflow.ArgumentError, match="a model is loaded already"):
        b.load(tmp_path / "gx.json")
    with pytest.raises(driftflow.IOError, match=r"a compensator with save\(\)"):
        driftflow.Compensator(n_min=2000).load(tmp_path / "none.json")
    # A prior window whose fit failed: not "before the prior window is complete (2000 of 2000)".
    c = driftflow.Compensator(n_min=2000, tau=3, m=5, l=12)
    with pytest.raises(driftflow.DataError):
        c.push_many(np.zeros(2000))
    with pytest.raises(driftflow.ArgumentError, match="the fit on the prior window failed"):
        c.save(tmp_path / "failed.json")


@pytest.mark.parametrize("keyword, value, flag", [
    ("tau", 0, "--tau"), ("m", 0, "--m"), ("n_max", 0, "--n-max"), ("r", -1, "--r"),
    ("min_rate", 0, "--min-rate")])
def test_error_a_special_value_written_as_a_number_is_out_of_range(keyword, value, flag):
    # Once taken as "auto", in silence, as the library's option structs hold it; the tool's
    # flags refuse it, and so do the keywords now, in the same words.
    for make in (lambda: driftflow.Compensator(n_min=2000, **{keyword: value}),
                 lambda: driftflow.filter(np.zeros(3000), n_min=2000, **{keyword: value})):
        with pytest.raises(driftflow.ArgumentError) as e:
            make()
        assert f"{keyword} = {value} is out of range" in str(e.value)
    status, _, err = cli("filter", MPU, "--columns", "gx_lsb", "--output", "/dev/null",
                         flag, value, check=False)
    assert status == 2 and f"{keyword} = {value} is out of range" in err


def test_the_word_auto_is_the_special_value():
    c = driftflow.Compensator(n_min=2000, tau="auto", m="auto", r="auto", min_rate="auto")
    assert c.options["tau"] == "auto" and c.options["r"] == "auto" and c.options["m"] == "auto"
    # The options dict makes the same configuration again, every option in it given.
    d = driftflow.Compensator(**driftflow.Compensator(n_min=2000, adaptive="none").options)
    assert d.options == driftflow.Compensator(n_min=2000, adaptive="none").options
    ar1 = driftflow.Compensator(n_min=2000, method="ar1_kf")
    assert driftflow.Compensator(**ar1.options).options == ar1.options


def test_error_an_integer_option_takes_no_fraction_and_no_overflow():
    with pytest.raises(driftflow.ArgumentError, match=r"^tau = 2.5 is not an integer"):
        driftflow.Compensator(n_min=2000, tau=2.5)
    # 2**31 was once shown as -2147483648, having passed through an int.
    with pytest.raises(driftflow.ArgumentError, match=r"^n_min = 2147483648 is out of range"):
        driftflow.filter(np.zeros(3000), n_min=2**31)


@pytest.mark.parametrize("options, message", [
    (dict(method="ar1_kf", q=0.5), "q is a parameter of method akf_psr, not of ar1_kf"),
    (dict(method="ar1_kf", tau=3), "tau is a parameter of method akf_psr, not of ar1_kf"),
    (dict(adaptive="none", motion_gate=3),
     "motion_gate is a parameter of adaptive motion and rest_level, not of none"),
    (dict(transition="paper", ridge=0.5),
     "ridge is a parameter of transition local_linear, not of paper")])
def test_error_an_option_the_configuration_would_not_read(options, message):
    # Accepted and ignored before (the report's q was the AR(1) fit's, not the 0.5 given).
    for make in (lambda: driftflow.Compensator(n_min=2000, **options),
                 lambda: driftflow.filter(np.zeros(3000), n_min=2000, **options)):
        with pytest.raises(driftflow.ArgumentError) as e:
            make()
        assert str(e.value) == message
