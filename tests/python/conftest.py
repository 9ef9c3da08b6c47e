# Shared fixtures of the Python package's tests. ctest runs each file with PYTHONPATH set to the
# build tree's python folder and DRIFTFLOW_CLI and DRIFTFLOW_SOURCE_DIR set (tests/CMakeLists.txt),
# so that the package and the tool of the same build are compared. The shared data set is
# ../shared beside the checkout, or DRIFTFLOW_SHARED when set; tests that need it skip without.
import csv
import json
import os
import shlex
import subprocess
from pathlib import Path

import numpy as np
import pytest

SOURCE = Path(os.environ.get("DRIFTFLOW_SOURCE_DIR", Path(__file__).resolve().parents[2]))
CLI = os.environ.get("DRIFTFLOW_CLI", str(SOURCE / "build" / "driftflow"))
SHARED = Path(os.environ.get("DRIFTFLOW_SHARED", SOURCE.parent / "shared"))
MPU = SOURCE / "pipelines" / "data" / "mpu6050_static_test.csv"


def read_columns(path):
    """A CSV file with a header as {name: float64 array}; empty cells are NaN."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    out = {}
    for k, name in enumerate(header):
        out[name] = np.array([float(r[k]) if r[k] != "" else np.nan for r in body])
    return out


def cli(*args, check=True):
    """Runs the tool; returns (status, stdout, stderr)."""
    p = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"{shlex.join([CLI, *map(str, args)])}: {p.stderr}")
    return p.returncode, p.stdout, p.stderr


def cli_json(*args):
    return json.loads(cli(*args)[1])


@pytest.fixture(scope="session")
def mpu():
    return read_columns(MPU)


def shared_file(relative):
    """A file of the shared data set's data/, or a skip naming what is missing."""
    p = SHARED / "data" / relative
    if not p.exists():
        pytest.skip(f"SKIPPED: the shared data set is absent ({p} not found)")
    return p
