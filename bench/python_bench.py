"""Benchmark of the Python package (not a test): Filter.update_batch over one BROAD recording
against the same loop in C++ alone (azimuth._core._loop_only: every row kept in a std::vector, as a
C++ program would), and per-sample
Filter.update() calls from Python. Prints ns per sample, best of --repeat runs.

    python3 bench/python_bench.py [--data ../shared/data/broad] [--filter qkf] [--repeat 7]
"""
import argparse
import gzip
import pathlib
import sys
import time

import numpy as np

import azimuth
from azimuth import _core


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=str(pathlib.Path(__file__).parents[1].parent / "shared" / "data" / "broad"))
    ap.add_argument("--filter", default="qkf")
    ap.add_argument("--repeat", type=int, default=7)
    a = ap.parse_args()
    files = sorted(pathlib.Path(a.data).glob("02_*.csv.gz")) or sorted(pathlib.Path(a.data).glob("*.csv.gz"))
    if not files:
        print(f"python_bench: no BROAD recording in {a.data}: skipped")
        return 0
    with gzip.open(files[0], "rt") as fh:
        header = fh.readline().strip().split(",")
        d = np.loadtxt(fh, delimiter=",")
    col = {n: i for i, n in enumerate(header)}
    pick = lambda *names: np.ascontiguousarray(d[:, [col[n] for n in names]])
    gyr, acc, mag = pick("gyr_x", "gyr_y", "gyr_z"), pick("acc_x", "acc_y", "acc_z"), pick("mag_x", "mag_y", "mag_z")
    rate = 2000.0 / 7.0
    n = len(gyr)

    def best(fn, repeat):
        t = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            fn()
            t.append(time.perf_counter() - t0)
        return min(t) / n * 1e9

    loop = best(lambda: _core._loop_only(a.filter, gyr, acc, mag, rate), a.repeat)
    batch = best(lambda: azimuth.Filter(a.filter, rate=rate).update_batch(gyr, acc, mag), a.repeat)

    def streaming():
        f = azimuth.Filter(a.filter, rate=rate)
        for k in range(n):
            f.update(gyr[k], acc[k], mag[k])

    per_sample = best(streaming, max(1, a.repeat // 3))
    print(f"{files[0].name}: {n} samples, filter {a.filter}")
    print(f"  C++ loop alone (run::Fuser, rows kept): {loop:8.1f} ns/sample")
    print(f"  update_batch:                          {batch:8.1f} ns/sample  ({100 * (batch / loop - 1):+.1f} % vs the C++ loop)")
    print(f"  update() per sample from Python:       {per_sample:8.0f} ns/sample")
    return 0


if __name__ == "__main__":
    sys.exit(main())
