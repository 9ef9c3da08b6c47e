"""The measurement of scripts/dask-scaling.sh, which says what it does. A file of its own: Dask
starts its worker processes by spawning, which imports the main module again.

    python3 scripts/dask_scaling.py FILES ROWS REPEAT WORK_DIR
"""
import logging
import os
import subprocess
import sys
import time
from pathlib import Path

import distributed

import driftflow.dask

PIPELINE = """pipeline: fleet
prior: 5000
sources:
  - {type: file, path: fleet/*.csv, columns: [gx_lsb, gy_lsb, gz_lsb], scale: 131}
stages:
  - {type: outlier_clip}
  - {type: normalise}
  - {type: cc_estimate}
  - {type: neighbours}
  - {type: akf}
sinks:
  - {type: csv, path: "out/{device}.csv"}
  - {type: report, path: out}
"""


def make_fleet(work, files, rows):
    """files recordings of rows rows, each the shipped MPU-6050's rows from its own offset."""
    lines = Path("pipelines/data/mpu6050_static_test.csv").read_text().strip().split("\n")
    header, body = lines[0], lines[1:]
    (work / "fleet").mkdir()
    for k in range(files):
        start = k * 97 % len(body)
        shifted = body[start:] + body[:start]
        chosen = [shifted[i % len(shifted)] for i in range(rows)]
        (work / "fleet" / f"dev{k:03d}.csv").write_text("\n".join([header] + chosen) + "\n")
    (work / "fleet.yaml").write_text(PIPELINE)
    return work / "fleet.yaml"


def main():
    files, rows, repeat, work = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), Path(sys.argv[4])
    yaml = make_fleet(work, files, rows)
    print(f"dask-scaling: {files} files x {rows} rows x 3 lanes, {os.cpu_count()} cores")
    cli = os.environ["DRIFTFLOW_CLI"]
    for _ in range(repeat):
        t = time.monotonic()
        subprocess.run([cli, "run", str(yaml), "--out", str(work / "cli"), "--quiet"], check=True)
        print(f"driftflow run (all cores): {time.monotonic() - t:.2f} s")
    for workers in (1, 2):
        with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                      host="127.0.0.1", dashboard_address=None,
                                      silence_logs=logging.ERROR) as cluster, \
                distributed.Client(cluster) as client:
            for _ in range(repeat):
                t = time.monotonic()
                driftflow.dask.run(yaml, client, out=work / f"dask{workers}", threads=1)
                plural = "es" if workers > 1 else ""
                print(f"dask, {workers} worker process{plural}: {time.monotonic() - t:.2f} s")
    a = sorted((work / "cli" / "out").glob("*.csv"))
    b = sorted((work / "dask2" / "out").glob("*.csv"))
    same = len(a) == len(b) == files and all(x.read_bytes() == y.read_bytes() for x, y in zip(a, b))
    print(f"outputs of dask (2 workers) and driftflow run equal: {same}")
    sys.exit(0 if same else 1)


if __name__ == "__main__":
    main()
