"""A pipeline's sources spread over the workers of a Dask cluster: one task per source file.

    >>> from distributed import Client
    >>> import driftflow.dask
    >>> client = Client("tcp://scheduler:8786")          # or distributed.LocalCluster()
    >>> report = driftflow.dask.run("fleet.yaml", client, out="/shared/out")

Each task runs the pipeline on one of its sources (``driftflow.run`` with that source alone)
on a worker, into a staging folder of its own under ``out``; only when the task has completed
are its files renamed into their places, so a worker that dies mid-task loses nothing and
duplicates nothing: Dask runs the task again elsewhere and its files replace nothing but
themselves. The client then merges the tasks' reports into the report.json and report.md that
``driftflow run`` would write for the whole pipeline. The outputs are the same files, bit for
bit, as ``driftflow run`` with the same ``out`` (docs/SCALING.md says what is parallel where,
and the limits).

The pipeline file, its inputs and ``out`` must be at the same paths on every worker (a shared
file system, or one machine). A source list can be a glob (``path: logs/*.csv``) or a manifest
(``manifest: fleet.txt``, one path a line): thousands of files are one pipeline.
"""

from __future__ import annotations

import json as _json
import os as _os
import shutil as _shutil
import time as _time
import uuid as _uuid
from typing import Any, Dict, List, Optional, Sequence, Union

from . import _driftflow as _core
from . import _texts
from ._driftflow import ArgumentError, DataError, Error, IOError

__all__ = ["run"]

_STAGING = ".driftflow-tasks"


def _commit(staging: str, out: str) -> List[str]:
    """Renames every file under staging to the same place under out; returns the new paths."""
    done = []
    for root, _dirs, files in _os.walk(staging):
        for name in sorted(files):
            src = _os.path.join(root, name)
            dest = _os.path.join(out, _os.path.relpath(src, staging))
            _os.makedirs(_os.path.dirname(dest), exist_ok=True)
            _os.replace(src, dest)  # atomic: the whole file or the one before
            done.append(dest)
    _shutil.rmtree(staging, ignore_errors=True)
    return done


def _task(pipeline: str, is_text: bool, sets: List[str], out: str, index: int,
          threads: int) -> Dict[str, Any]:
    """One source of the pipeline, run on a worker. A driftflow error is returned, not raised:
    the data of one file does not improve on another worker, and the other files go on."""
    staging = _os.path.join(out, _STAGING, f"{index}-{_uuid.uuid4().hex}")
    try:
        summary, report = _core._run(pipeline, is_text, sets, staging, threads, index)
    except Error as e:
        _shutil.rmtree(staging, ignore_errors=True)
        report = _json.dumps(e.report) if getattr(e, "report", None) else ""
        return {"index": index, "error": str(e), "kind": type(e).__name__, "report": report}
    outputs = _commit(staging, out)
    return {"index": index, "error": None, "report": report, "outputs": outputs,
            "rows": summary["rows_written"], "lanes": summary["lanes"],
            "status": summary["status"]}


def _write_atomic(path: str, text: str) -> None:
    _os.makedirs(_os.path.dirname(_os.path.abspath(path)), exist_ok=True)
    tmp = f"{path}.tmp-{_uuid.uuid4().hex}"
    with open(tmp, "w") as f:
        f.write(text)
    _os.replace(tmp, path)


_KINDS = {"DataError": DataError, "ArgumentError": ArgumentError, "IOError": IOError}


def run(
    pipeline_yaml: Union[str, "_os.PathLike[str]"],
    client: Any,
    out: Union[str, "_os.PathLike[str]"],
    set: Optional[Sequence[str]] = None,
    threads: int = 1,
) -> Dict[str, Any]:
    """Run a pipeline on a Dask cluster, one task per source, as ``driftflow run`` would.

    pipeline_yaml: the YAML file (a path every worker can read), or its text.
    client: a distributed.Client.
    out: where relative output paths resolve (as ``driftflow run --out``): a folder every
        worker can write, on a shared file system for a cluster of machines.
    set: "key.path=value" changes, as ``driftflow run --set``.
    threads: oneTBB threads per task (the lanes of a source in parallel); the tasks of a worker
        process run one at a time per Dask thread, so keep threads x the worker's threads at
        its cores.

    Returns the merged report (report.json's dict), also written where the pipeline's report
    sink writes it; without a report sink, the summary ``driftflow.run`` returns. A pipeline
    that does not validate, a file that cannot be opened and a lane named twice are errors
    before any task runs. A file whose task fails is named with its error in the report and in
    the error raised at the end (driftflow.DataError, ArgumentError or IOError, with .report),
    after every other file has been run and written; this is where failing runs differ from
    ``driftflow.run``, which stops at its first failure. A file too short for the prior window
    fails its task and writes nothing, where ``driftflow.run`` of the whole pipeline writes it
    uncompensated when another file was compensated.
    """
    start = _time.monotonic()
    # Checked here, not in each task (once "1 of 1 sources failed: ...: threads = -1").
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ArgumentError(f"threads = {threads!r}: expected an integer of at least 1")
    p = _os.fspath(pipeline_yaml)
    is_text = "\n" in p
    out = _os.path.abspath(_os.fspath(out))
    sets = _texts(set, "set")
    plan = _core._plan(p, is_text, sets, out)
    report = plan["report"]
    task_sets = list(sets)
    if report is not None:
        # The tasks write their plots; the client writes the merged report.json and report.md.
        task_sets += [f'sinks[{report["sink"]}].json=""', f'sinks[{report["sink"]}].markdown=""']
    token = _uuid.uuid4().hex[:8]
    n = len(plan["sources"])
    futures = client.map(
        _task,
        [p] * n, [is_text] * n, [task_sets] * n, [out] * n, list(range(n)), [int(threads)] * n,
        key=[f"driftflow-{plan['pipeline']}-{i}-{token}" for i in range(n)],
        pure=False,
    )
    results = sorted(client.gather(futures), key=lambda r: r["index"])
    _shutil.rmtree(_os.path.join(out, _STAGING), ignore_errors=True)
    parts, errors, svg, failed = [], [], [], []
    for r in results:
        src = plan["sources"][r["index"]]
        if r["report"]:
            parts.append(r["report"])
            svg.append(report["svg"][r["index"]] if report else "")
        if r["error"]:
            failed.append(r)
            if not r["report"]:
                errors.append(f"{src['path']}: {r['error']}")
    merged_json, merged_md = _core._merge_reports(parts, errors, svg, _time.monotonic() - start)
    if report is not None:
        if report["json"]:
            _write_atomic(report["json"], merged_json)
        if report["markdown"]:
            _write_atomic(report["markdown"], merged_md)
    merged = _json.loads(merged_json)
    if report is None:
        # No report sink: the summary run() returns for such a pipeline (once an empty report).
        done = [r for r in results if not r["error"]]
        merged = {
            "pipeline": plan["pipeline"],
            "status": "failed" if failed else (
                "interrupted" if any(r["status"] != "complete" for r in done) else "complete"),
            "seconds": _time.monotonic() - start,
            "outputs": [o for r in done for o in r["outputs"]],
            "rows_written": [x for r in done for x in r["rows"]],
            "lanes": [lane for r in done for lane in r["lanes"]],
        }
    if failed:
        first = failed[0]
        cls = _KINDS.get(first["kind"], Error)
        lines = [f"{plan['sources'][r['index']]['path']}: {r['error']}" for r in failed]
        e = cls(f"{len(failed)} of {n} sources failed: " + "; ".join(lines))
        e.sample = None
        e.report = merged
        raise e
    return merged
