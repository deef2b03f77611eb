#!/usr/bin/env python3
"""qkf-offline and qkf beside VQF's offline smoother (peer-bench's vqf-offline) on every BROAD
recording, in one run: per trial, per BROAD group, per half of splits.csv. Usage:

    bench/offline_compare.py [BUILD_DIR] [BROAD_DIR]

Runs `azimuth eval --filter qkf --filter qkf-offline` once and peer-bench (--only vqf_offline) on
each trial; prints total / heading / inclination RMSE [deg]. Standard library only."""
import csv
import os
import subprocess
import sys
import tempfile

here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
build = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "build")
broad = sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "..", "shared", "data", "broad")
peer = os.path.join(here, "..", "shared", "tools", "peer-bench", "run.sh")

groups = {r["trial"]: r["groups"].split("|") for r in csv.DictReader(open(os.path.join(broad, "baselines.csv")))}
half = {r["trial"]: "half " + r["half"] for r in csv.DictReader(open(os.path.join(broad, "splits.csv")))}
res = {}  # trial -> filter -> (total, heading, inclination)
with tempfile.TemporaryDirectory() as out:
    subprocess.run([os.path.join(build, "azimuth"), "eval", "--data", broad, "--filter", "qkf",
                    "--filter", "qkf-offline", "-o", out], check=True, capture_output=True)
    for r in csv.DictReader(open(os.path.join(out, "results.csv"))):
        res.setdefault(r["trial"], {})[r["filter"]] = tuple(
            float(r[k]) for k in ("total_rmse_deg", "heading_rmse_deg", "inclination_rmse_deg"))
for trial in sorted(res):
    p = subprocess.run([peer, os.path.join(broad, trial + ".csv.gz"), "--only", "vqf_offline",
                        "--rounds", "1"], check=True, capture_output=True, text=True)
    for line in p.stdout.splitlines():
        f = line.split()
        if f and f[0] == "vqf-offline" and f[1] == "double":
            res[trial]["vqf-offline"] = tuple(float(x) for x in f[-3:])
names = ["qkf", "qkf-offline", "vqf-offline"]
print("%-46s %s" % ("trial", "  ".join("%-17s" % n for n in names)))
for trial in sorted(res):
    print("%-46s %s" % (trial, "  ".join("%5.2f %5.2f %5.2f" % res[trial][n] for n in names)))
sets = {}
for t in res:
    for g in groups.get(t, []) + [half.get(t, "?")]:
        sets.setdefault(g, []).append(t)
print("\nmeans (total / heading / inclination, deg)")
for g in sorted(sets, key=lambda g: (g != "all_trials", g)):
    ts = sets[g]
    cells = []
    for n in names:
        m = [sum(res[t][n][i] for t in ts) / len(ts) for i in range(3)]
        cells.append("%5.2f %5.2f %5.2f" % tuple(m))
    ahead = all(sum(res[t]["qkf-offline"][i] for t in ts) < sum(res[t]["vqf-offline"][i] for t in ts)
                for i in range(3))
    print("%-20s (%2d) %s  %s" % (g, len(ts), "  ".join(cells), "ahead" if ahead else "BEHIND"))
