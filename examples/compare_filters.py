"""Notebook-style example: load a BROAD recording with numpy, run two filters, score them the
BROAD way and plot their errors over time with matplotlib to a PNG.

    python3 examples/compare_filters.py [RECORDING.csv.gz] [-o errors.png] [--no-plot]

The plot needs matplotlib (Debian: apt-get install python3-matplotlib; scripts/setup.sh python
installs it); --no-plot prints the scores alone.

Default recording: ../shared/data/broad/02_undisturbed_slow_rotation_B.csv.gz (BROAD, CC-BY-4.0;
Laidig et al. 2021). Any CSV in the BROAD layout works: t_s, gyr_x..z [rad/s], acc_x..z [m/s^2],
mag_x..z [uT], qw..qz (reference, sensor to ENU), movement (0/1: the samples that are scored).
"""
import argparse
import gzip
import pathlib

import numpy as np

import azimuth

# %% The recording, as numpy arrays.
here = pathlib.Path(__file__).resolve().parent
ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("recording", nargs="?",
                default=str(here.parent.parent / "shared" / "data" / "broad" / "02_undisturbed_slow_rotation_B.csv.gz"))
ap.add_argument("-o", "--output", default="errors.png")
ap.add_argument("--no-plot", action="store_true", help="print the scores only (no matplotlib)")
args = ap.parse_args()
if not args.no_plot:
    try:
        import matplotlib
    except ModuleNotFoundError:
        raise SystemExit("compare_filters.py: the plot needs matplotlib (apt-get install "
                         "python3-matplotlib, or pip install matplotlib); --no-plot prints the "
                         "scores without it")
with gzip.open(args.recording, "rt") if args.recording.endswith(".gz") else open(args.recording) as fh:
    header = fh.readline().strip().split(",")
    data = np.loadtxt(fh, delimiter=",")
col = {name: i for i, name in enumerate(header)}
cols = lambda *names: np.ascontiguousarray(data[:, [col[n] for n in names]])
t = data[:, col["t_s"]]
gyr, acc, mag = cols("gyr_x", "gyr_y", "gyr_z"), cols("acc_x", "acc_y", "acc_z"), cols("mag_x", "mag_y", "mag_z")
q_ref = cols("qw", "qx", "qy", "qz")  # the optical reference, sensor to ENU
scored = (data[:, col["movement"]] == 1) & np.isfinite(q_ref).all(axis=1) if "movement" in col \
    else np.isfinite(q_ref).all(axis=1)
print(f"{pathlib.Path(args.recording).name}: {len(t)} samples, {t[-1] - t[0]:.0f} s, "
      f"{np.median(np.diff(t)) * 1e3:.2f} ms per sample")

# %% Two filters, in the reference's frame (ENU), batch: the loop runs in C++.
results = {}
for name in ("qkf", "madgwick"):
    out = azimuth.Filter(name, frame="enu").update_batch(gyr, acc, mag, t=t)
    err = azimuth.eval.errors(out.quaternion, q_ref, frame="enu")
    results[name] = err
    total, heading, incl = err.rmse_deg(scored)
    print(f"{name:>10}: RMSE total {total:.2f}, heading {heading:.2f}, inclination {incl:.2f} deg")

# %% The errors over time; unscored samples left out (gaps, not lines across them).
if args.no_plot:
    raise SystemExit(0)
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, axes = plt.subplots(2, 1, sharex=True, figsize=(10, 6))
for name, err in results.items():
    for ax, series, label in ((axes[0], err.heading, "heading"), (axes[1], err.inclination, "inclination")):
        y = np.where(scored, np.degrees(series), np.nan)
        ax.plot(t - t[0], y, lw=0.8, label=name)
        ax.set_ylabel(f"{label} error [deg]")
axes[0].set_title(pathlib.Path(args.recording).name + ": orientation errors (BROAD recipe)")
axes[1].set_xlabel("time [s]")
for ax in axes:
    ax.grid(alpha=0.3)
    ax.legend()
fig.tight_layout()
fig.savefig(args.output, dpi=120)
print(f"wrote {args.output}")
