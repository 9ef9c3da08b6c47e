"""driftflow: random-drift compensation for MEMS gyroscopes (AKF-PSR), from Python.

The same library as the command-line tool ``driftflow``, with numpy arrays in and out:

    >>> import numpy as np, driftflow
    >>> x = np.loadtxt("pipelines/data/mpu6050_static_test.csv", delimiter=",",
    ...                skiprows=1, usecols=1)
    >>> y, report = driftflow.filter(x, n_min=5000)      # the pipeline of `driftflow filter`
    >>> report["ratio"]                                   # comp_std / raw_std after the prior

    >>> c = driftflow.Compensator(n_min=2000)             # one axis, sample by sample
    >>> outputs = c.push_many(x)

Options are the keyword arguments of ``driftflow filter`` with ``_`` for ``-``
(``n_min``, ``adaptive``, ``k_sigma``, ...); ``driftflow.stages()`` lists every one with its
range, default and unit. Errors are ``driftflow.Error``: ``DataError`` (data the method
cannot use), ``ArgumentError`` (an option or a pipeline), ``IOError`` (a file), each with the
one-line message the tool prints.

Long work (filter, run, allan, estimate, push_many) runs without the GIL; filter() and run()
stop cleanly on Ctrl-C and then raise KeyboardInterrupt. A fleet of files spread over
machines: driftflow.dask.run() (docs/SCALING.md).
"""

from __future__ import annotations

import json as _json
import os as _os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as _np

from ._driftflow import (  # noqa: F401  (re-exported)
    ArgumentError,
    Compensator,
    DataError,
    Error,
    IOError,
    __version__,
)
from . import _driftflow as _core

__all__ = [
    "Compensator",
    "filter",
    "estimate",
    "allan",
    "run",
    "stages",
    "scan_kernel",
    "Error",
    "DataError",
    "ArgumentError",
    "IOError",
    "__version__",
]


def _texts(value: Any, name: str) -> List[str]:
    """A list of texts (or paths): one text alone is a list of one, not of its characters."""
    if value is None:
        return []
    if isinstance(value, (str, _os.PathLike)):
        return [_os.fspath(value)]
    try:
        items = list(value)
    except TypeError:
        raise ArgumentError(f"{name}: expected a text or a list of texts") from None
    out = []
    for v in items:
        if not isinstance(v, (str, _os.PathLike)):
            raise ArgumentError(f"{name}: expected texts, not {type(v).__name__}")
        out.append(_os.fspath(v))
    return out


def _columns_of(values: Any, columns: Optional[Sequence[str]], default: str):
    """The values as a 2-D float64 array (a view where the layout allows) and its names."""
    names = None
    if hasattr(values, "columns") and hasattr(values, "to_numpy"):  # a pandas DataFrame
        names = [str(c) for c in values.columns]
        values = values.to_numpy(dtype=_np.float64)
    elif hasattr(values, "name") and hasattr(values, "to_numpy"):  # a pandas Series
        names = [str(values.name)] if values.name is not None else None
        values = values.to_numpy(dtype=_np.float64)
    try:
        a = _np.asarray(values, dtype=_np.float64)
    except (TypeError, ValueError) as e:
        raise ArgumentError(f"values: not an array of numbers ({e})") from None
    one = a.ndim == 1
    if one:
        a = a[:, _np.newaxis]
    if a.ndim != 2:
        raise ArgumentError(f"values: expected a 1-D or 2-D array, got {a.ndim} dimensions")
    if a.shape[1] == 0:  # once an empty result, its rows lost without a word
        raise ArgumentError(f"values: {a.shape[0]} rows of no column: give at least one column")
    if columns is not None:
        names = [str(c) for c in ([columns] if isinstance(columns, str) else columns)]
    if names is None:
        names = [default] if one else [f"{default}{k}" for k in range(a.shape[1])]
    if len(names) != a.shape[1]:
        raise ArgumentError(f"columns: {len(names)} names for {a.shape[1]} columns")
    return a, names, one


def filter(
    values: Any,
    *,
    columns: Optional[Sequence[str]] = None,
    time: Any = None,
    rate: Optional[float] = None,
    max_rows: Optional[int] = None,
    bad_rows: Optional[str] = None,
    max_excursion: Optional[float] = None,
    threads: Optional[int] = None,
    device: str = "values",
    plot: Optional[Union[str, "_os.PathLike[str]"]] = None,
    **options: Any,
) -> Tuple[_np.ndarray, Dict[str, Any]]:
    """Compensate one gyro column, or each column of a 2-D array, as ``driftflow filter`` does.

    values: a 1-D array (one lane), or 2-D of shape (rows, columns), one lane per column,
        filtered in parallel; a pandas DataFrame or Series gives its column names. float64 is
        read in place, any other dtype is converted.
    columns: the lanes' names (default "x" for 1-D, "x0", "x1", ... for 2-D); a name ending
        in _dps or _rads gives the report's Allan figures in deg/s or rad/s.
    time: time stamps in seconds, one per row (the file's t_s column): the sample period for
        the Allan figures, and gaps and reorderings counted. rate: the sample rate in Hz
        instead.
    max_rows, bad_rows ("hold", "skip", "predict" or "fail" for a NaN or Inf after the prior
        window), max_excursion, threads: as the tool's flags.
    plot: also draw the tool's SVG plot to this file.
    **options: the method's options (n_min, adaptive, transition, tau, m, l, q, r, ...).

    Returns (outputs, report): outputs has the shape of values (fewer rows with max_rows):
    the raw values inside the prior window, the compensated ones after it, NaN for a bad
    row skipped or predicted; report is the lane's object of report.json (for 2-D: a dict of
    them by column name, as report.json is).

    Raises ArgumentError for a bad option, DataError for data the method cannot use (a NaN
    inside the prior window, too few rows), IOError when the plot cannot be written.
    """
    a, names, one = _columns_of(values, columns, "x")
    t = None
    if time is not None:
        try:
            t = _np.asarray(time, dtype=_np.float64)
        except (TypeError, ValueError) as e:
            raise ArgumentError(
                f"time: expected the time stamps in seconds, one number per row ({e})"
            ) from None
    kwargs = dict(options)
    for k, v in (
        ("rate", rate),
        ("max_rows", max_rows),
        ("bad_rows", bad_rows),
        ("max_excursion", max_excursion),
        ("threads", threads),
    ):
        if v is not None:
            kwargs[k] = v
    out, report = _core._filter(a, names, t, device, _os.fspath(plot) if plot else "", kwargs)
    report = _json.loads(report)
    if one:
        return out[:, 0], report[names[0]]
    return out, report


def estimate(
    values: Any, *, column: str = "x", **options: Any
) -> Dict[str, Any]:
    """The C-C estimate of tau and m on the first n_min values, as ``driftflow estimate --json``.

    values: one column's samples (1-D), at least n_min of them.
    **options: n_min, t_max, tau_rule, m_rule, m_max, k_sigma, threads (the tool's flags).

    Returns the dict of ``estimate --json``: tau, tau_w, m, m_unclamped, the curves t, s_bar,
    ds_bar and s_cor, warnings, and the inputs of the estimate ("file" is left out).
    """
    try:
        a = _np.asarray(values, dtype=_np.float64)
    except (TypeError, ValueError) as e:
        raise ArgumentError(f"values: not an array of numbers ({e})") from None
    return _json.loads(_core._estimate(a, column, options))


def allan(
    values: Any,
    rate_hz: float,
    *,
    columns: Optional[Sequence[str]] = None,
    taus: str = "octave",
    min_clusters: float = 9,
    max_tau: Optional[float] = None,
    unit: Optional[str] = None,
    scale: float = 1.0,
) -> Dict[str, Any]:
    """The exact Allan analysis of ``driftflow allan``: deviations with intervals, N, B, K.

    values: rates at rest, 1-D or 2-D (one series per column). rate_hz: the sample rate.
    taus: "octave", "decade", "decade:N" or "all". min_clusters: the largest cluster time has
    at least this many non-overlapping clusters. max_tau: the largest cluster time in s.
    unit: "deg/s" or "rad/s" (default: from the column name, or deg/s with a scale).
    scale: input units per deg/s (131 for MPU-6050 counts).

    Returns the column's object of the JSON contract of ``driftflow allan --json`` (rate_hz,
    n, unit, tau_s, adev, adev_lo, adev_hi, mdev, hdev, clusters, noise, kalibr); for 2-D a
    dict of them by column name. docs/ALLAN.md says how each figure is read.
    """
    a, names, one = _columns_of(values, columns, "x")
    if a.shape[0] == 0:
        raise ArgumentError("allan: values holds no sample")
    # Given, it must be a bound: 0 was once taken for none, as the library's option holds it.
    if max_tau is not None and not (float(max_tau) > 0 and _np.isfinite(float(max_tau))):
        raise ArgumentError(f"allan: max_tau = {max_tau} must be a positive number of seconds")
    r = _json.loads(
        _core._allan(
            a, names, float(rate_hz), taus, float(min_clusters), float(max_tau or 0),
            unit or "", float(scale),
        )
    )
    return r[names[0]] if one else r


def run(
    pipeline_yaml: Union[str, "_os.PathLike[str]"],
    set: Optional[Sequence[str]] = None,
    out: Optional[Union[str, "_os.PathLike[str]"]] = None,
    threads: Optional[int] = None,
) -> Dict[str, Any]:
    """Run a YAML pipeline, as ``driftflow run PIPELINE.yaml --set ... --out DIR``.

    pipeline_yaml: the YAML file (or, when it holds a line break, the YAML text itself, its
        relative paths then resolving against the current folder).
    set: "key.path=value" changes before validation ("prior=2000", "sources[0].path=b.csv").
    out: where relative output paths resolve instead of the YAML's folder.
    threads: worker threads (default: one per core).

    Returns the report (the dict of the pipeline's report.json) when the pipeline has a report
    sink; else {pipeline, status, seconds, outputs, rows_written, lanes}.
    Raises ArgumentError for a pipeline that does not validate (every problem, one a line),
    IOError for a file that cannot be read or written, DataError for data the run cannot use;
    a run that failed part way has its report (what was written) in the error's .report.
    """
    p = _os.fspath(pipeline_yaml)
    is_text = "\n" in p
    summary, report = _core._run(
        p, is_text, _texts(set, "set"), _os.fspath(out) if out else "", int(threads or 0)
    )
    return _json.loads(report) if report else summary


def stages(plugins: Sequence[str] = ()) -> List[Dict[str, Any]]:
    """The stage types a pipeline can use, from their declarations, as ``driftflow stages``.

    Each is a dict {name, kind, origin, summary, details, example, rules, params}, params a
    list of {name, type, unit, accepts, default, doc, min, max, choices, auto, required,
    alias}. plugins: also load these plugins (paths or file names). As the tool, it loads the
    installed plugins (and those in DRIFTFLOW_PLUGIN_PATH): their adaptive rules are then known
    to Compensator and filter() in this process too.
    """
    return _json.loads(_core._stages(_texts(plugins, "plugins")))


def scan_kernel() -> str:
    """The neighbour scan's kernel in this process: "avx512vnni", "avx512", "avx2" or "none".

    The widest this CPU runs, at most the one the environment variable DRIFTFLOW_SIMD names
    (read once, at the first call or the first search); every kernel gives the same outputs,
    only the speed differs. Raises ArgumentError when DRIFTFLOW_SIMD holds another value.
    """
    return _core._scan_kernel()
