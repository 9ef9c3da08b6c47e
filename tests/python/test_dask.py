# driftflow.dask.run on a real distributed.LocalCluster: two worker processes on 127.0.0.1.
import json
import logging
import os
import re
import shlex
import signal
import socket
import subprocess
import threading
import time

import numpy as np
import pytest

import driftflow
import driftflow.dask
from conftest import MPU, SOURCE, cli

distributed = pytest.importorskip(
    "distributed", reason="python3-distributed is missing: bash scripts/install-deps.sh")


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  silence_logs=logging.ERROR) as cluster:
        with distributed.Client(cluster) as c:
            yield c


def make_fleet(root, n, repeat=1, broken=None):
    """n recordings of the MPU-6050 (each cut and shifted differently) under root/fleet."""
    lines = MPU.read_text().strip().split("\n")
    header, body = lines[0], lines[1:]
    (root / "fleet").mkdir(parents=True, exist_ok=True)
    for k in range(n):
        rows = (body[k * 50:] + body[:k * 50]) * repeat
        if k == broken:
            rows[100] = "1.00,nan,1,2"  # inside the prior window: the run of this file fails
        (root / "fleet" / f"dev{k:02d}.csv").write_text("\n".join([header] + rows) + "\n")
    return sorted((root / "fleet").glob("*.csv"))


PIPELINE = """pipeline: fleet
prior: 3000
sources:
  - {{type: file, {where}, columns: [gx_lsb, gy_lsb], scale: 131}}
stages:
  - {{type: outlier_clip}}
  - {{type: normalise}}
  - {{type: cc_estimate}}
  - {{type: neighbours}}
  - {{type: akf}}
sinks:
  - {{type: csv, path: "out/{{device}}.csv"}}
  - {{type: report, path: out, svg: "{{device}}.svg"}}
"""


def write_pipeline(root, where="path: fleet/*.csv"):
    p = root / "fleet.yaml"
    p.write_text(PIPELINE.format(where=where))
    return p


def without_timings(report):
    r = json.loads(json.dumps(report))
    r.pop("seconds")
    for lane in r["lanes"].values():
        lane.pop("seconds")
    return r


def same_outputs(a, b):
    names = sorted(p.name for p in (a / "out").iterdir())
    assert names == sorted(p.name for p in (b / "out").iterdir())
    for name in names:
        if name in ("report.json", "report.md"):
            continue
        assert (a / "out" / name).read_bytes() == (b / "out" / name).read_bytes(), name
    ra = json.loads((a / "out" / "report.json").read_text())
    rb = json.loads((b / "out" / "report.json").read_text())
    assert without_timings(ra) == without_timings(rb)
    timing = re.compile(r"in [0-9.e+-]+ s")
    ma = timing.sub("", (a / "out" / "report.md").read_text())
    mb = timing.sub("", (b / "out" / "report.md").read_text())
    assert ma == mb
    return names


def test_the_outputs_equal_driftflow_run(client, tmp_path):
    make_fleet(tmp_path, 4)
    yaml = write_pipeline(tmp_path)
    cli("run", yaml, "--out", tmp_path / "cli", "--quiet")
    report = driftflow.dask.run(yaml, client, out=tmp_path / "dask")
    names = same_outputs(tmp_path / "cli", tmp_path / "dask")
    assert len([n for n in names if n.endswith(".csv")]) == 4
    assert [s["device"] for s in report["sources"]] == ["dev00", "dev01", "dev02", "dev03"]
    assert not (tmp_path / "dask" / ".driftflow-tasks").exists()


def test_a_manifest_keeps_its_order(client, tmp_path):
    files = make_fleet(tmp_path, 3)
    (tmp_path / "fleet.txt").write_text(
        "# three devices\n" + "\n".join(str(f.relative_to(tmp_path)) for f in reversed(files)))
    yaml = write_pipeline(tmp_path, "manifest: fleet.txt")
    cli("run", yaml, "--out", tmp_path / "cli", "--quiet")
    report = driftflow.dask.run(yaml, client, out=tmp_path / "dask")
    same_outputs(tmp_path / "cli", tmp_path / "dask")
    assert [s["device"] for s in report["sources"]] == ["dev02", "dev01", "dev00"]


def test_a_worker_killed_mid_run_loses_and_duplicates_no_row(client, tmp_path):
    # Some 600,000 rows a file: a task takes about a second here, long enough to be caught
    # running on a machine four times as fast.
    make_fleet(tmp_path, 4, repeat=60)
    yaml = write_pipeline(tmp_path)
    cli("run", yaml, "--out", tmp_path / "cli", "--quiet")
    pids = client.run(os.getpid)
    done = {}

    def go():
        done["report"] = driftflow.dask.run(yaml, client, out=tmp_path / "dask")

    t = threading.Thread(target=go)
    t.start()
    victim, running = None, []
    deadline = time.monotonic() + 60
    while victim is None and time.monotonic() < deadline:
        for worker, tasks in client.processing().items():
            running = [k for k in tasks if str(k).startswith("driftflow-fleet-")]
            if running and worker in pids:
                victim = worker
                break
        else:
            time.sleep(0.01)
    assert victim is not None, "no task started within a minute"
    os.kill(pids[victim], signal.SIGKILL)  # while the scheduler has its task running there
    t.join(timeout=600)
    assert not t.is_alive()
    # The nanny started a new worker process in its place, and the lost task ran again.
    assert pids[victim] not in client.run(os.getpid).values()
    same_outputs(tmp_path / "cli", tmp_path / "dask")
    rows = [s["rows"] for s in done["report"]["sources"]]
    assert len(rows) == 4 and all(r == rows[0] for r in rows)


def test_an_error_in_one_file_names_it_and_keeps_the_others(client, tmp_path):
    make_fleet(tmp_path, 3, broken=1)
    yaml = write_pipeline(tmp_path)
    with pytest.raises(driftflow.DataError) as e:
        driftflow.dask.run(yaml, client, out=tmp_path / "dask")
    assert str(e.value).startswith("1 of 3 sources failed: ")
    assert "dev01.csv" in str(e.value) and "inside the prior window" in str(e.value)
    report = e.value.report
    assert report["status"] == "failed" and "dev01.csv" in report["error"]
    assert [s["device"] for s in report["sources"]] == ["dev00", "dev02"]
    out = tmp_path / "dask" / "out"
    assert (out / "dev00.csv").exists() and (out / "dev02.csv").exists()
    assert not (out / "dev01.csv").exists()
    assert json.loads((out / "report.json").read_text())["status"] == "failed"


def test_a_lane_twice_a_missing_file_and_bad_threads_fail_before_any_task(client, tmp_path):
    # Each was once found in the tasks, after the other files were run and written.
    make_fleet(tmp_path, 2)
    yaml = write_pipeline(tmp_path, "path: fleet/dev00.csv}\n  - {type: file, path: fleet/dev00.csv")
    with pytest.raises(driftflow.ArgumentError, match="lane dev00.gx_lsb exists twice"):
        driftflow.dask.run(yaml, client, out=tmp_path / "twice")
    assert not (tmp_path / "twice" / "out").exists()
    yaml = write_pipeline(tmp_path, "path: fleet/dev00.csv}\n  - {type: file, path: fleet/none.csv")
    with pytest.raises(driftflow.Error, match="none.csv"):
        driftflow.dask.run(yaml, client, out=tmp_path / "missing")
    assert not (tmp_path / "missing" / "out").exists()
    with pytest.raises(driftflow.ArgumentError, match="threads = -1"):
        driftflow.dask.run(write_pipeline(tmp_path), client, out=tmp_path / "t", threads=-1)


def test_without_a_report_sink_the_summary_is_run_s(client, tmp_path):
    # Once {"lanes": {}, "sources": [], ...}: an empty report.
    make_fleet(tmp_path, 2)
    yaml = tmp_path / "noreport.yaml"
    yaml.write_text(PIPELINE.format(where="path: fleet/*.csv").split("  - {type: report")[0])
    got = driftflow.dask.run(yaml, client, out=tmp_path / "dask")
    want = driftflow.run(yaml, out=tmp_path / "run")
    assert got["status"] == want["status"] == "complete"
    assert got["lanes"] == want["lanes"] and got["rows_written"] == want["rows_written"]
    assert [os.path.basename(o) for o in got["outputs"]] == [
        os.path.basename(o) for o in want["outputs"]]


def test_a_live_source_is_refused(client, tmp_path):
    yaml = tmp_path / "live.yaml"
    yaml.write_text("pipeline: live\nsources: [{type: serial, port: /dev/null, device: imu, "
                    "columns: [gx]}]\nsinks: [{type: csv, path: o.csv}]\n")
    with pytest.raises(driftflow.ArgumentError, match="live device"):
        driftflow.dask.run(yaml, client, out=tmp_path)


def test_the_cluster_commands_of_scaling_md_serve_a_run(tmp_path):
    """docs/SCALING.md's `dask scheduler` and `dask worker` lines as printed, SCHEDULER being
    this machine (and their port another, free one when 8786 is taken), then a run on them."""
    text = (SOURCE / "docs" / "SCALING.md").read_text()
    lines = [l.split("#")[0].strip() for l in text.split("\n") if l.startswith("dask ")]
    assert [l.split()[1] for l in lines] == ["scheduler", "worker"]
    port = 8786
    with socket.socket() as s:
        if s.connect_ex(("127.0.0.1", port)) == 0:
            s2 = socket.socket()
            s2.bind(("127.0.0.1", 0))
            port = s2.getsockname()[1]
            s2.close()
    commands = [l.replace("SCHEDULER", "127.0.0.1").replace("8786", str(port)) for l in lines]
    procs = [subprocess.Popen(shlex.split(c), cwd=tmp_path, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL) for c in commands]
    try:
        make_fleet(tmp_path, 2)
        yaml = write_pipeline(tmp_path)
        cli("run", yaml, "--out", tmp_path / "cli", "--quiet")
        with distributed.Client(f"tcp://127.0.0.1:{port}", timeout=60) as c:
            c.wait_for_workers(1, timeout=60)
            driftflow.dask.run(yaml, c, out=tmp_path / "dask", threads=1)
        same_outputs(tmp_path / "cli", tmp_path / "dask")
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=60)
