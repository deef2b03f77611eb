"""Azimuth: attitude and heading from a magnetometer, an accelerometer and a gyroscope.

The filters, calibration fits, simulator and error metrics of the Azimuth C++ library, numpy in
and numpy out. Units are SI (rad, rad/s, m/s^2, s); the magnetometer may be in any unit (uT,
nT, gauss, normalised) for the default filter ``qkf``. Quaternions are Hamilton, scalar first
(w, x, y, z), and map the sensor frame to the navigation frame (``frame="ned"`` or ``"enu"``):
``v_n = q_nb * v_b``.

    import azimuth
    f = azimuth.Filter("qkf", rate=100.0)
    out = f.update_batch(gyr, acc, mag)          # (N, 3) arrays
    out.quaternion                               # (N, 4)
"""
from __future__ import annotations

import enum
import json
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import _core

__all__ = ["Filter", "BatchResult", "Status", "filters", "simulate", "scenarios", "Calibration",
           "calib", "eval", "wmm"]

Status = enum.IntFlag("Status", dict(_core.STATUS_FLAGS))
Status.__doc__ = ("Status bits of one sample (include/azimuth/core/status.hpp): what the filter "
                  "did with it and why.")


def filters() -> list:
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
    estimate [rad/s] (NaN for filters without one); status (N,) Status bits."""

    quaternion: np.ndarray
    euler: np.ndarray
    heading: np.ndarray
    bias: np.ndarray
    status: np.ndarray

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

    update(gyr, acc, mag=None, dt=None) -> Status   one sample: gyr [rad/s], acc [m/s^2]
           (specific force), mag (None or NaN: 6D), dt [s]
    update_batch(gyr, acc, mag=None, t=None, dt=None) -> BatchResult   (N, 3) arrays; the loop
           runs in C++ with the GIL released; C-contiguous float64 input is not copied
    quaternion, euler, heading, bias, status        the latest outputs

    The filters and their parameters:
{_params_doc()}
    """

    def __init__(self, name: str = "qkf", rate: Optional[float] = None, frame: str = "ned",
                 **params):
        self._f = _core.Filter(name, 0.0 if rate is None else float(rate), frame, params)
        self.frame = frame

    def update(self, gyr, acc, mag=None, dt: Optional[float] = None) -> Status:
        return Status(self._f.update(np.asarray(gyr, float), np.asarray(acc, float),
                                     None if mag is None else np.asarray(mag, float), dt))

    def update_batch(self, gyr, acc, mag=None, t=None, dt=None) -> BatchResult:
        out = self._f.update_batch(gyr, acc, mag, t, dt)
        return BatchResult(**out)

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
    def name(self) -> str:
        return self._f.name

    @property
    def parameters(self) -> dict:
        """The parameters in effect (SI units)."""
        return self._f.parameters

    def __repr__(self) -> str:
        return f"azimuth.Filter({self.name!r}, frame={self.frame!r})"


def wmm(lat_deg: float, lon_deg: float, height_m: float = 0.0,
        decimal_year: float = 2025.0) -> dict:
    """The World Magnetic Model 2025 at a place and time: x, y, z (north, east, down), h and f in
    nT, declination and inclination in degrees, and whether the date is in 2025.0-2030.0. Height
    above the WGS-84 ellipsoid in metres."""
    return _core.wmm(lat_deg, lon_deg, height_m, decimal_year)


def scenarios() -> list:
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
    axis: list
    position: list
    truth: dict


def simulate(scenario: str, seed: int = 1, duration: float = 0.0) -> Simulation:
    """Simulates one of scenarios() with the paper's sensors (duration 0: the scenario's own)."""
    return Simulation(**_core.simulate(scenario, int(seed), float(duration)))


class Calibration:
    """A calibration file (the JSON of `azimuth calibrate`): linear models raw -> SI per sensor,
    ``v = M raw + o``. load / save read and write the same file as the command line."""

    def __init__(self, document: Optional[dict] = None):
        self.document = document or {"schema": "azimuth-calibration", "version": 1}
        self._models = _core.parse_calibration(json.dumps(self.document), "<calibration>") \
            if any(k in self.document for k in ("gyroscope", "accelerometer", "magnetometer")) else {}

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

    def with_fit(self, fit: dict) -> "Calibration":
        """A copy with the sensor section of one fit (from azimuth.calib) added or replaced."""
        doc = dict(self.document)
        doc.update({k: v for k, v in json.loads(fit["_json"]).items()
                    if k in ("gyroscope", "accelerometer", "magnetometer")})
        return Calibration(doc)

    def apply(self, gyr=None, acc=None, mag=None):
        """Applies the models present to (N, 3) raw readings; returns (gyr, acc, mag), each
        calibrated, passed through unchanged where the file has no model, or None."""
        out = []
        for key, raw in (("gyroscope", gyr), ("accelerometer", acc), ("magnetometer", mag)):
            if raw is None:
                out.append(None)
                continue
            a = np.asarray(raw, dtype=float)
            if a.ndim != 2 or a.shape[1] != 3:
                raise ValueError(f"{key}: expected shape (N, 3), got {a.shape}")
            m = self._models.get(key)
            out.append(a if m is None else a @ np.asarray(m["M"]).T + np.asarray(m["o"]))
        return tuple(out)


class calib:  # noqa: N801 (a namespace, as azimuth.calib.<fit>)
    """The calibration fits of `azimuth calibrate`, on numpy arrays. Each returns a dict with the
    model ('linear': M and o of v = M raw + o) and its quality figures; pass it to
    Calibration().with_fit(...) to build a calibration file."""

    @staticmethod
    def error_separation(raw, platform_deg, dip_deg=None, field_uT=0.0) -> dict:
        """Magnetometer by error separation (eqs. 6-7): raw (N, 3) [LSB] with the platform's
        encoder angles (N, 3) yaw, pitch, roll [deg] (NaN while moving)."""
        return _core.mag_fit(raw, platform_deg, "error-separation", dip_deg, float(field_uT))

    @staticmethod
    def ellipsoid(raw, field_uT=0.0) -> dict:
        """Magnetometer by ellipsoid fitting: raw (N, 3) [LSB] turned through all directions."""
        return _core.mag_fit(raw, None, "ellipsoid", None, float(field_uT))

    @staticmethod
    def traditional(raw, field_uT=0.0) -> dict:
        """Magnetometer by the traditional method (per-axis scale and offset)."""
        return _core.mag_fit(raw, None, "traditional", None, float(field_uT))

    @staticmethod
    def accelerometer_six_position(raw, position=None, min_samples=100) -> dict:
        """Accelerometer by six-position least squares (eq. 8, 12 coefficients): raw (N, 3) [LSB]
        and each row's position label (z_down, z_up, y_down, y_up, x_down, x_up or '')."""
        return _core.accel_fit(raw, list(position) if position is not None else [], int(min_samples))

    @staticmethod
    def gyroscope_rates(raw, rate_dps=None, axis=None) -> dict:
        """Gyroscope by three positions at six rates (eqs. 12-17): raw (N, 3) [LSB], each row's
        table rate [deg/s] (NaN when not at speed) and axis ('x', 'y' or 'z')."""
        return _core.gyro_fit(raw, rate_dps, list(axis) if axis is not None else [])


class eval:  # noqa: N801 (a namespace, as azimuth.eval.errors)
    """Orientation errors the BROAD way (docs/evaluation.md)."""

    @dataclass
    class Errors:
        """Per-sample errors [rad] of q_err = q_est * q_ref^-1: total angle, heading (about the
        vertical) and inclination (of the vertical)."""

        total: np.ndarray
        heading: np.ndarray
        inclination: np.ndarray

        def rmse_deg(self, mask=None) -> tuple:
            """RMSE of (total, heading, inclination) [deg] over the rows where mask is true."""
            sel = np.ones(len(self.total), bool) if mask is None else np.asarray(mask, bool)
            ok = sel & np.isfinite(self.total)
            return tuple(float(np.degrees(np.sqrt(np.mean(x[ok] ** 2))))
                         for x in (self.total, self.heading, self.inclination))

    @staticmethod
    def errors(q_est, q_ref, frame: str = "ned", est_frame: Optional[str] = None) -> "eval.Errors":
        """Errors of estimates q_est (N, 4) against references q_ref (N, 4), both w, x, y, z,
        sensor to navigation frame. frame: the references' frame ("ned" or "enu"); est_frame:
        the estimates' frame (default: the same)."""
        d = _core.errors(q_est, q_ref, est_frame or frame, frame)
        return eval.Errors(**d)
