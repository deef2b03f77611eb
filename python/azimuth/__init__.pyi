# Type stubs of the azimuth package (python/azimuth/__init__.py).
import enum
from typing import Any, Optional

import numpy as np
import numpy.typing as npt

class Status(enum.IntFlag):
    INITIALISED: int
    NOT_INITIALISED: int
    GYR_MISSING: int
    ACC_MISSING: int
    MAG_MISSING: int
    ACC_UNUSABLE: int
    MAG_UNUSABLE: int
    TILT_UPDATE: int
    HEADING_UPDATE: int
    BAD_DT: int
    HEADING_UNKNOWN: int
    NUMERICAL_ERROR: int
    REST: int
    ACC_REJECTED: int
    MAG_REJECTED: int
    MAG_NEW_FIELD: int
    HARD_IRON: int
    GAP: int
    GYR_SATURATED: int
    IMPLAUSIBLE: int
    TILT_REACQUIRED: int
    HEADING_REACQUIRED: int

def filters() -> list[dict[str, Any]]: ...
def scenarios() -> list[tuple[str, str]]: ...
def wmm(lat_deg: float, lon_deg: float, height_m: float = ...,
        decimal_year: float = ...) -> dict[str, float | bool]: ...

class BatchResult:
    quaternion: np.ndarray
    euler: np.ndarray
    heading: np.ndarray
    bias: np.ndarray
    status: np.ndarray
    def flags(self, k: int) -> Status: ...

class Filter:
    frame: str
    def __init__(self, name: str = ..., rate: Optional[float] = ..., frame: str = ..., **params: float) -> None: ...
    def update(self, gyr: npt.ArrayLike, acc: npt.ArrayLike, mag: Optional[npt.ArrayLike] = ...,
               dt: Optional[float] = ...) -> Status: ...
    def update_batch(self, gyr: npt.ArrayLike, acc: npt.ArrayLike, mag: Optional[npt.ArrayLike] = ...,
                     t: Optional[npt.ArrayLike] = ..., dt: Optional[Any] = ...) -> BatchResult: ...
    def reset(self) -> None: ...
    @property
    def quaternion(self) -> np.ndarray: ...
    @property
    def euler(self) -> np.ndarray: ...
    @property
    def heading(self) -> float: ...
    @property
    def bias(self) -> np.ndarray: ...
    @property
    def status(self) -> Status: ...
    @property
    def name(self) -> str: ...
    @property
    def parameters(self) -> dict[str, float]: ...

class Simulation:
    name: str
    description: str
    rate: float
    t: np.ndarray
    q_nb: np.ndarray
    gyr: np.ndarray
    acc: np.ndarray
    mag: np.ndarray
    gyr_raw: np.ndarray
    acc_raw: np.ndarray
    mag_raw: np.ndarray
    platform_deg: np.ndarray
    rate_dps: np.ndarray
    axis: list[str]
    position: list[str]
    truth: dict[str, Any]

def simulate(scenario: str, seed: int = ..., duration: float = ...) -> Simulation: ...

class Calibration:
    document: dict[str, Any]
    def __init__(self, document: Optional[dict[str, Any]] = ...) -> None: ...
    @classmethod
    def load(cls, path: str) -> Calibration: ...
    def save(self, path: str) -> None: ...
    def with_fit(self, fit: dict[str, Any]) -> Calibration: ...
    def apply(self, gyr: Optional[npt.ArrayLike] = ..., acc: Optional[npt.ArrayLike] = ...,
              mag: Optional[npt.ArrayLike] = ...) -> tuple[Optional[np.ndarray], Optional[np.ndarray], Optional[np.ndarray]]: ...

class calib:
    @staticmethod
    def error_separation(raw: npt.ArrayLike, platform_deg: npt.ArrayLike, dip_deg: Optional[float] = ...,
                         field_uT: float = ...) -> dict[str, Any]: ...
    @staticmethod
    def ellipsoid(raw: npt.ArrayLike, field_uT: float = ...) -> dict[str, Any]: ...
    @staticmethod
    def traditional(raw: npt.ArrayLike, field_uT: float = ...) -> dict[str, Any]: ...
    @staticmethod
    def accelerometer_six_position(raw: npt.ArrayLike, position: Optional[list[str]] = ...,
                                   min_samples: int = ...) -> dict[str, Any]: ...
    @staticmethod
    def gyroscope_rates(raw: npt.ArrayLike, rate_dps: Optional[npt.ArrayLike] = ...,
                        axis: Optional[list[str]] = ...) -> dict[str, Any]: ...

class eval:
    class Errors:
        total: np.ndarray
        heading: np.ndarray
        inclination: np.ndarray
        def rmse_deg(self, mask: Optional[npt.ArrayLike] = ...) -> tuple[float, float, float]: ...
    @staticmethod
    def errors(q_est: npt.ArrayLike, q_ref: npt.ArrayLike, frame: str = ...,
               est_frame: Optional[str] = ...) -> eval.Errors: ...
