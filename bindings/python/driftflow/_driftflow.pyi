# Type stubs of the extension module driftflow._driftflow. The package's own functions
# (driftflow.filter, estimate, allan, run, stages) are typed in __init__.py.
import os
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Error(Exception):
    """Every error driftflow raises; the message is the line the tool prints."""

    sample: Optional[int]
    report: Optional[Dict[str, Any]]

class DataError(Error, ValueError):
    """Data the method cannot use (a NaN inside the prior window, a constant prior)."""

class ArgumentError(Error, ValueError):
    """An option out of its range or unknown, an array of the wrong shape, a bad pipeline."""

class IOError(Error, OSError):
    """A file or device that cannot be opened, read or written."""

class Compensator:
    """One gyro axis compensated sample by sample (AKF-PSR or the AR(1) baseline)."""

    def __init__(self, **options: Any) -> None: ...
    def push(self, x: float) -> float: ...
    def push_many(self, x: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    @property
    def ready(self) -> bool: ...
    @property
    def tau(self) -> Optional[int]: ...
    @property
    def m(self) -> Optional[int]: ...
    @property
    def l(self) -> Optional[int]: ...
    @property
    def q(self) -> Optional[float]: ...
    @property
    def r(self) -> Optional[float]: ...
    @property
    def samples(self) -> int: ...
    @property
    def nonfinite(self) -> int: ...
    @property
    def options(self) -> Dict[str, Any]: ...
    def model(self) -> Dict[str, Any]: ...
    def save(self, path: Union[str, "os.PathLike[str]"], lane: str = "compensator") -> None: ...
    def load(self, path: Union[str, "os.PathLike[str]"], lane: str = "compensator") -> None: ...

def _filter(
    values: npt.NDArray[np.float64],
    columns: List[str],
    time: Optional[npt.NDArray[np.float64]],
    device: str,
    plot: str,
    options: Dict[str, Any],
) -> Tuple[npt.NDArray[np.float64], str]: ...
def _estimate(values: npt.NDArray[np.float64], name: str, options: Dict[str, Any]) -> str: ...
def _allan(
    values: npt.NDArray[np.float64],
    columns: List[str],
    rate_hz: float,
    taus: str,
    min_clusters: float,
    max_tau: float,
    unit: str,
    scale: float,
) -> str: ...
def _run(
    pipeline: str, is_text: bool, sets: List[str], out: str, threads: int
) -> Tuple[Dict[str, Any], str]: ...
def _stages(plugins: List[str]) -> str: ...
def _scan_kernel() -> str: ...
