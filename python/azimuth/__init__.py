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
from ._api import (BatchResult, Calibration, Filter, Fit, Merged, Simulation, Status, axes,
                   calib, eval, filters, merge_sensors, scenarios, simulate, wmm)
from ._core import __version__

__all__ = ["Filter", "BatchResult", "Status", "filters", "simulate", "Simulation", "scenarios",
           "Calibration", "Fit", "calib", "eval", "wmm", "axes", "merge_sensors", "Merged",
           "__version__"]
