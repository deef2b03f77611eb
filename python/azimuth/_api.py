"""The implementation of the azimuth package (import azimuth, not this module). Its annotated
signatures are the one source of the package's type stub (azimuth/__init__.pyi, written by
scripts/gen-python-stubs.py and checked against the module by the Python tier)."""
from __future__ import annotations

import enum
import json
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
import numpy.typing as npt

from . import _core  # type: ignore[attr-defined]  # the extension; the stub is of azimuth

# The status bits are the core's table (include/azimuth/core/status.hpp, docs/status.md).
Status = enum.IntFlag("Status", dict(_core.STATUS_FLAGS))  # type: ignore[misc]
Status.__doc__ = ("Status bits of one sample (docs/status.md): what the filter did with it and why. "
                  "Status.describe(bits) gives the meaning of each bit set.")


def _describe(bits: int) -> dict:
    """{name: what it means} of each bit set in bits (the core's table)."""
    return {name: _core.STATUS_TEXTS[name] for name, b in _core.STATUS_FLAGS.items() if int(bits) & b}


Status.describe = staticmethod(_describe)  # type: ignore[attr-defined]


def filters() -> list[dict[str, Any]]:
    """The filters and their parameters (name, unit, default, range, meaning): the core's tables."""
    return _core.filters()


def _params_doc() -> str:
    lines = []
    for f in _core.filters():
        lines.append(f"{f['name']}: {f['description']}")
        for p in f["params"]:
            unit = "" if p["unit"] == "-" else " " + p["unit"]
            if p["switch"]:
                rng = "0 or 1"
            else:
                rng = f"{p['min']:g} .. {p['max']:g}" + (", 0 = off" if p["zero_is_off"] else "")
            lines.append(f"    {p['name']} = {p['default']:g}{unit}  ({rng})  {p['help']}")
    return "\n".join(lines)


@dataclass
class BatchResult:
    """The outputs of ``Filter.update_batch``, one row per input row (NaN before the filter is
    initialised): quaternion (N, 4) w, x, y, z; euler (N, 3) ZYX yaw, pitch, roll [rad] in the
    filter's frame; heading (N,) clockwise from north [rad, 0..2pi); bias (N, 3) the gyro-bias
    estimate [rad/s] (NaN for filters without one); status (N,) Status bits. The outputs of
    `fuse --outputs`, under its names: gravity (N, 3) what the accelerometer reads at rest
    [m/s^2, body]; lin_acc (N, 3) the accelerometer less it [m/s^2, body]; lin_acc_n (N, 3) the
    same in the navigation frame; tilt_sigma, heading_sigma (N,) 1-sigma [rad]; bias_sigma (N, 3)
    [rad/s]; hard_iron (N, 3) the offset subtracted [the magnetometer's unit] (NaN where the
    filter has none)."""

    quaternion: np.ndarray
    euler: np.ndarray
    heading: np.ndarray
    bias: np.ndarray
    status: np.ndarray
    gravity: np.ndarray
    lin_acc: np.ndarray
    lin_acc_n: np.ndarray
    tilt_sigma: np.ndarray
    heading_sigma: np.ndarray
    bias_sigma: np.ndarray
    hard_iron: np.ndarray

    @property
    def mag_disturbed(self) -> np.ndarray:
        """(N,) bool: the field was judged disturbed (not fused) on that row."""
        return (self.status & int(Status["MAG_REJECTED"])) != 0

    @property
    def acc_disturbed(self) -> np.ndarray:
        """(N,) bool: the accelerometer was rejected (a sustained acceleration) on that row."""
        return (self.status & int(Status["ACC_REJECTED"])) != 0

    def flags(self, k: int) -> Status:
        """The status of row k as named flags."""
        return Status(int(self.status[k]))


class Filter:
    __doc__ = f"""An orientation filter by name, streaming or in batch.

    Filter(name="qkf", rate=None, frame="ned", **params)

    name   one of azimuth.filters(): the default "qkf", "qkf-paper", "ekf", "cf", "madgwick",
           "mahony"
    rate   sample rate [Hz]; dt = 1 / rate when update() is given no dt (batch: no t and no dt)
    frame  navigation frame of the outputs, "ned" (default) or "enu"
    params the filter's parameters, in the units listed below; a value outside its range, or an
           unknown name, raises ValueError

    update() takes one sample, update_batch() arrays; the properties quaternion, euler, heading,
    bias and status hold the latest outputs.

    The filters and their parameters:
{_params_doc()}
    """

    def __init__(self, name: str = "qkf", rate: Optional[float] = None, frame: str = "ned",
                 **params: float) -> None:
        self._f = _core.Filter(name, 0.0 if rate is None else float(rate), frame, params)
        self.frame: str = frame

    def update(self, gyr: npt.ArrayLike, acc: npt.ArrayLike, mag: Optional[npt.ArrayLike] = None,
               dt: Optional[float] = None) -> Status:
        """One sample: gyr [rad/s], acc [m/s^2] (specific force), mag (None or NaN: 6D), dt [s]
        (None: 1 / rate)."""
        if self.name == "qkf-offline":
            raise ValueError("qkf-offline smooths a whole recording: use smooth() or "
                             "update_batch() with all of it")
        return Status(self._f.update(np.asarray(gyr, float), np.asarray(acc, float),
                                     None if mag is None else np.asarray(mag, float), dt))

    def update_batch(self, gyr: npt.ArrayLike, acc: npt.ArrayLike,
                     mag: Optional[npt.ArrayLike] = None, t: Optional[npt.ArrayLike] = None,
                     dt: Optional[npt.ArrayLike] = None) -> BatchResult:
        """(N, 3) arrays, and t (N,) [s] or dt (a number or (N,)) or neither (1 / rate); the loop
        runs in C++ with the GIL released; C-contiguous float64 input is not copied. For
        "qkf-offline" the arrays are the whole recording, smoothed (smooth())."""
        if self.name == "qkf-offline":
            return self.smooth(gyr, acc, mag, t, dt)
        out = self._f.update_batch(gyr, acc, mag, t, dt)
        return BatchResult(**out)

    def smooth(self, gyr: npt.ArrayLike, acc: npt.ArrayLike, mag: Optional[npt.ArrayLike] = None,
               t: Optional[npt.ArrayLike] = None,
               dt: Optional[npt.ArrayLike] = None) -> BatchResult:
        """The whole recording smoothed (as `azimuth fuse --offline`, docs/offline.md): qkf's
        forward pass and a Rauch-Tung-Striebel pass over its error state, with the rejections of
        the field and of accelerations decided with hindsight. Arrays as update_batch; the
        filter ("qkf" or "qkf-offline", its parameters, frame and rate) is not changed. The
        result's tilt_sigma and heading_sigma are the smoothed 1-sigma [rad]; hard_iron is NaN."""
        return BatchResult(**self._f.smooth(gyr, acc, mag, t, dt))

    def reset(self) -> None:
        """Forgets everything: the next sample initialises the filter again."""
        self._f.reset()

    @property
    def quaternion(self) -> np.ndarray:
        """q_nb (w, x, y, z), sensor to navigation frame; NaN before initialisation."""
        return self._f.quaternion

    @property
    def euler(self) -> np.ndarray:
        """ZYX Euler angles (yaw, pitch, roll) [rad] in the filter's frame."""
        return self._f.euler

    @property
    def heading(self) -> float:
        """Heading, clockwise from north [rad, 0..2pi)."""
        return self._f.heading

    @property
    def bias(self) -> np.ndarray:
        """The gyro-bias estimate b_b [rad/s] (NaN for filters without one)."""
        return self._f.bias

    @property
    def status(self) -> Status:
        """The status of the last sample, as named flags."""
        return Status(self._f.status_bits)

    @property
    def gravity(self) -> np.ndarray:
        """What the accelerometer reads at rest in this attitude [m/s^2, body]."""
        return self._f.outputs["gravity"]

    @property
    def lin_acc(self) -> np.ndarray:
        """The accelerometer less gravity [m/s^2, body]."""
        return self._f.outputs["lin_acc"]

    @property
    def lin_acc_n(self) -> np.ndarray:
        """The linear acceleration in the navigation frame [m/s^2] (x-io Fusion's "earth")."""
        return self._f.outputs["lin_acc_n"]

    @property
    def tilt_sigma(self) -> float:
        """1-sigma of the tilt [rad] (NaN for filters without a covariance)."""
        return float(self._f.outputs["tilt_sigma"])

    @property
    def heading_sigma(self) -> float:
        """1-sigma of the heading [rad]."""
        return float(self._f.outputs["heading_sigma"])

    @property
    def bias_sigma(self) -> np.ndarray:
        """1-sigma of the gyro-bias estimate [rad/s]."""
        return self._f.outputs["bias_sigma"]

    @property
    def hard_iron(self) -> np.ndarray:
        """The hard-iron offset subtracted [the magnetometer's unit], zero while none is."""
        return self._f.outputs["hard_iron"]

    @property
    def mag_disturbed(self) -> bool:
        """The field was judged disturbed (not fused) on the last sample."""
        return bool(self.status & Status["MAG_REJECTED"])

    @property
    def acc_disturbed(self) -> bool:
        """The accelerometer was rejected on the last sample."""
        return bool(self.status & Status["ACC_REJECTED"])

    @property
    def name(self) -> str:
        return self._f.name

    @property
    def parameters(self) -> dict[str, float]:
        """The parameters in effect (SI units)."""
        return self._f.parameters

    def __repr__(self) -> str:
        return f"azimuth.Filter({self.name!r}, frame={self.frame!r})"


@dataclass
class Merged:
    """Sensors recorded one per file, merged by time as `fuse --gyr --acc --mag` merges them: one
    row per gyro sample; t (N,) [s] from `origin` (the earliest first stamp, e.g.
    "1735689600123456789 ns"); gyr, acc (N, 3); mag (N, 3) or None. Each accelerometer and
    magnetometer sample is taken at its own time and carried to the gyro times after it by the
    gyro's rotation; NaN before a sensor's first sample or more than 3 periods after its last.
    Filter.update_batch(m.gyr, m.acc, m.mag, t=m.t) fuses it."""

    t: np.ndarray
    gyr: np.ndarray
    acc: np.ndarray
    mag: Optional[np.ndarray]
    origin: str


def merge_sensors(gyr_t: npt.ArrayLike, gyr: npt.ArrayLike, acc_t: npt.ArrayLike,
                  acc: npt.ArrayLike, mag_t: Optional[npt.ArrayLike] = None,
                  mag: Optional[npt.ArrayLike] = None, time_unit: str = "s") -> Merged:
    """Merges per-sensor arrays by time (integer stamps, e.g. epoch ns as int64, are kept exact:
    the first stamp is subtracted as an integer). Values in SI; time_unit "s", "ms", "us" or
    "ns"."""
    if (mag_t is None) != (mag is None):
        raise ValueError("mag_t and mag: give both or neither")
    return Merged(**_core.merge_sensors(gyr_t, gyr, acc_t, acc, mag_t, mag, time_unit))


def axes(spec: str) -> np.ndarray:
    """The mounting of --axes as a rotation matrix R_bs (v_b = R_bs @ v_s): "y,x,-z" (body x =
    sensor y, body y = sensor x, body z = -sensor z; the 24 right-handed orders), "q:w,x,y,z"
    (q_bs, scalar first) or "rpy_deg:roll,pitch,yaw". ValueError for a mirror image or a bad
    spec."""
    return np.asarray(_core.axes(str(spec)))


def wmm(lat_deg: float, lon_deg: float, height_m: float = 0.0,
        decimal_year: float = 2025.0) -> dict[str, Any]:
    """The World Magnetic Model 2025 at a place and time: x, y, z (north, east, down), h and f in
    nT, declination and inclination in degrees, and whether the date (2025.0-2030.0) and the
    height (-1 km to 850 km above the WGS-84 ellipsoid, in metres) are in the model's validity."""
    return _core.wmm(lat_deg, lon_deg, height_m, decimal_year)


def scenarios() -> list[tuple[str, str]]:
    """The simulator's named scenarios as (name, description)."""
    return _core.scenarios()


@dataclass
class Simulation:
    """A simulated recording with exact truth: t [s]; q_nb (N, 4) truth, NED; gyr, acc, mag the
    readings in SI / uT without the sensor error models; gyr_raw, acc_raw, mag_raw the raw
    readings [LSB] through the paper's error models (what a calibration starts from); the session
    columns platform_deg (N, 3) [deg], rate_dps (N,), axis, position (NaN / "" where they do not
    apply); truth: the simulated sensors' error models (mag_k [LSB/uT], mag_C, mag_b [LSB], and
    acc, gyr as v = M raw + o)."""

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


def simulate(scenario: str, seed: int = 1, duration: float = 0.0) -> Simulation:
    """Simulates one of scenarios() with the paper's sensors (duration 0: the scenario's own)."""
    return Simulation(**_core.simulate(scenario, int(seed), float(duration)))


class Calibration:
    """A calibration file (the JSON of `azimuth calibrate`): linear models raw -> SI per sensor,
    ``v = M raw + o``. load / save read and write the same file as the command line."""

    def __init__(self, document: Optional[dict[str, Any]] = None) -> None:
        self.document: dict[str, Any] = document or {"schema": "azimuth-calibration", "version": 1}
        self._models = _core.parse_calibration(json.dumps(self.document), "<calibration>") \
            if any(k in self.document
                   for k in ("gyroscope", "accelerometer", "magnetometer", "mounting")) else {}

    @classmethod
    def load(cls, path: str) -> "Calibration":
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        _core.parse_calibration(text, str(path))  # validates, naming the file
        return cls(json.loads(text))

    def save(self, path: str) -> None:
        with open(path, "w", encoding="utf-8") as fh:
            json.dump(self.document, fh, indent=2)
            fh.write("\n")

    def with_fit(self, fit: dict[str, Any]) -> "Calibration":
        """A copy with the sensor section of one fit (from azimuth.calib) added or replaced."""
        doc = dict(self.document)
        doc.update({k: v for k, v in json.loads(fit["_json"]).items()
                    if k in ("gyroscope", "accelerometer", "magnetometer")})
        return Calibration(doc)

    def noise_parameters(self) -> dict[str, float]:
        """The sensor's measured noise (`azimuth calibrate noise`) as the default filter's
        parameters, {} without a noise section: ``azimuth.Filter("qkf", **cal.noise_parameters())``
        uses them, as ``fuse --use-noise`` does."""
        noise = self.document.get("noise", {})
        return {str(k): float(v) for k, v in noise.get("parameters", {}).items()}

    def with_mounting(self, axes: str = "", gyr: str = "", acc: str = "",
                      mag: str = "") -> "Calibration":
        """A copy with the mounting section `azimuth calibrate mount` writes: `axes` the part's
        axes in the body frame, `gyr` / `acc` / `mag` a sensor's in the part's, each as
        azimuth.axes() takes it ("y,x,-z", "q:w,x,y,z", "rpy_deg:r,p,y")."""
        text = _core.mounting_json(json.dumps(self.document), axes, gyr, acc, mag)
        return Calibration(json.loads(text))

    def apply(self, gyr: Optional[npt.ArrayLike] = None, acc: Optional[npt.ArrayLike] = None,
              mag: Optional[npt.ArrayLike] = None
              ) -> tuple[Optional[np.ndarray], Optional[np.ndarray], Optional[np.ndarray]]:
        """Applies the models present to (N, 3) raw readings, then the mounting (v_b = R_bs v),
        as fuse does; returns (gyr, acc, mag), each calibrated, passed through unchanged where
        the file has neither, or None."""
        out: list[Optional[np.ndarray]] = []
        for key, raw in (("gyroscope", gyr), ("accelerometer", acc), ("magnetometer", mag)):
            if raw is None:
                out.append(None)
                continue
            a = np.asarray(raw, dtype=float)
            if a.ndim != 2 or a.shape[1] != 3:
                raise ValueError(f"{key}: expected shape (N, 3), got {a.shape}")
            m = self._models.get(key)
            v = a if m is None else a @ np.asarray(m["M"]).T + np.asarray(m["o"])
            mount = self._models.get("mounting")
            out.append(v if mount is None else v @ np.asarray(mount[key]).T)
        return out[0], out[1], out[2]


class Fit(dict[str, Any]):
    """A calibration fit (a dict): the model ('linear': M and o of v = M raw + o, per sensor) and
    its quality figures. Calibration().with_fit(fit) adds it to a calibration file; printed, it
    shows the model and the figures (the file section it carries for with_fit is left out)."""

    def __repr__(self) -> str:
        return "Fit(" + repr({k: v for k, v in self.items() if not k.startswith("_")}) + ")"


class calib:  # noqa: N801 (a namespace, as azimuth.calib.<fit>)
    """The calibration fits of `azimuth calibrate`, on numpy arrays. Each returns a dict with the
    model ('linear': M and o of v = M raw + o) and its quality figures, as a Fit; pass it to
    Calibration().with_fit(...) to build a calibration file."""

    @staticmethod
    def error_separation(raw: npt.ArrayLike, platform_deg: npt.ArrayLike,
                         dip_deg: Optional[float] = None, field_uT: float = 0.0) -> Fit:
        """Magnetometer by error separation (eqs. 6-7): raw (N, 3) [LSB] with the platform's
        encoder angles (N, 3) yaw, pitch, roll [deg] (NaN while moving)."""
        return Fit(_core.mag_fit(raw, platform_deg, "error-separation", dip_deg, float(field_uT)))

    @staticmethod
    def ellipsoid(raw: npt.ArrayLike, field_uT: float = 0.0) -> Fit:
        """Magnetometer by ellipsoid fitting: raw (N, 3) [LSB] turned through all directions."""
        return Fit(_core.mag_fit(raw, None, "ellipsoid", None, float(field_uT)))

    @staticmethod
    def traditional(raw: npt.ArrayLike, field_uT: float = 0.0) -> Fit:
        """Magnetometer by the traditional method (per-axis scale and offset)."""
        return Fit(_core.mag_fit(raw, None, "traditional", None, float(field_uT)))

    @staticmethod
    def accelerometer_six_position(raw: npt.ArrayLike, position: Optional[list[str]] = None,
                                   min_samples: int = 100) -> Fit:
        """Accelerometer by six-position least squares (eq. 8, 12 coefficients): raw (N, 3) [LSB]
        and each row's position label (z_down, z_up, y_down, y_up, x_down, x_up or '')."""
        return Fit(_core.accel_fit(raw, list(position) if position is not None else [], int(min_samples)))

    @staticmethod
    def gyroscope_rates(raw: npt.ArrayLike, rate_dps: Optional[npt.ArrayLike] = None,
                        axis: Optional[list[str]] = None) -> Fit:
        """Gyroscope by three positions at six rates (eqs. 12-17): raw (N, 3) [LSB], each row's
        table rate [deg/s] (NaN when not at speed) and axis ('x', 'y' or 'z')."""
        return Fit(_core.gyro_fit(raw, rate_dps, list(axis) if axis is not None else []))


class eval:  # noqa: N801 (a namespace, as azimuth.eval.errors)
    """Orientation errors the BROAD way (docs/evaluation.md)."""

    @dataclass
    class Errors:
        """Per-sample errors [rad] of q_err = q_est * q_ref^-1: total angle, heading (about the
        vertical) and inclination (of the vertical)."""

        total: np.ndarray
        heading: np.ndarray
        inclination: np.ndarray

        def rmse_deg(self, mask: Optional[npt.ArrayLike] = None) -> tuple[float, float, float]:
            """RMSE of (total, heading, inclination) [deg] over the rows where mask is true."""
            sel = np.ones(len(self.total), bool) if mask is None else np.asarray(mask, bool)
            ok = sel & np.isfinite(self.total)
            t, h, i = (float(np.degrees(np.sqrt(np.mean(x[ok] ** 2))))
                       for x in (self.total, self.heading, self.inclination))
            return t, h, i

    @staticmethod
    def errors(q_est: npt.ArrayLike, q_ref: npt.ArrayLike, frame: str = "ned",
               est_frame: Optional[str] = None) -> "eval.Errors":
        """Errors of estimates q_est (N, 4) against references q_ref (N, 4), both w, x, y, z,
        sensor to navigation frame. frame: the references' frame ("ned" or "enu"); est_frame:
        the estimates' frame (default: the same)."""
        d = _core.errors(q_est, q_ref, est_frame or frame, frame)
        return eval.Errors(**d)
