"""The Python package as a user sees it: numpy in, numpy out, the same numbers as the command line.

Run by the full tier (scripts/test-python.sh) with the package built from this checkout;
AZIMUTH_CLI names the azimuth executable, AZIMUTH_SOURCE_DIR the checkout.
"""
import gzip
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import azimuth

SOURCE = pathlib.Path(os.environ.get("AZIMUTH_SOURCE_DIR", pathlib.Path(__file__).parents[2]))
CLI = os.environ.get("AZIMUTH_CLI", str(SOURCE / "build" / "azimuth"))
EXAMPLE = SOURCE / "examples" / "synthetic_rotation.csv.gz"
BROAD = pathlib.Path(os.environ.get("AZIMUTH_BROAD_DIR", SOURCE.parent / "shared" / "data" / "broad"))


def load_csv(path):
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as fh:
        header = fh.readline().strip().split(",")
        data = np.loadtxt(fh, delimiter=",", ndmin=2)
    return {name: data[:, i] for i, name in enumerate(header)}


def columns(d, *names):
    return np.column_stack([d[n] for n in names])


def fuse_cli(path, tmp_path, filter_name, frame):
    out = tmp_path / f"{filter_name}.csv"
    subprocess.run([CLI, "fuse", str(path), "--filter", filter_name, "--frame", frame, "--digits", "17",
                    "-o", str(out)], check=True, capture_output=True)
    return load_csv(out)


@pytest.mark.parametrize("name", [f["name"] for f in azimuth.filters()])
def test_batch_equals_the_command_line(name, tmp_path):
    d = load_csv(EXAMPLE)
    f = azimuth.Filter(name, frame="enu")
    out = f.update_batch(columns(d, "gyr_x", "gyr_y", "gyr_z"), columns(d, "acc_x", "acc_y", "acc_z"),
                         columns(d, "mag_x", "mag_y", "mag_z"), t=d["t_s"])
    ref = fuse_cli(EXAMPLE, tmp_path, name, "enu")
    q_ref = columns(ref, "qw", "qx", "qy", "qz")
    assert out.quaternion.shape == q_ref.shape
    assert np.array_equal(np.isnan(out.quaternion), np.isnan(q_ref))
    ok = ~np.isnan(q_ref)
    assert np.max(np.abs(out.quaternion[ok] - q_ref[ok])) <= 1e-12
    assert np.array_equal(out.status, ref["status"].astype(np.uint32))


def test_batch_equals_the_command_line_on_a_broad_recording(tmp_path):
    files = sorted(BROAD.glob("*.csv.gz"))
    if not files:
        pytest.skip(f"BROAD data not found at {BROAD}: skipped")
    d = load_csv(files[1] if len(files) > 1 else files[0])
    f = azimuth.Filter("qkf", frame="enu")
    out = f.update_batch(columns(d, "gyr_x", "gyr_y", "gyr_z"), columns(d, "acc_x", "acc_y", "acc_z"),
                         columns(d, "mag_x", "mag_y", "mag_z"), t=d["t_s"])
    ref = fuse_cli(files[1] if len(files) > 1 else files[0], tmp_path, "qkf", "enu")
    q_ref = columns(ref, "qw", "qx", "qy", "qz")
    ok = ~np.isnan(q_ref)
    assert np.max(np.abs(out.quaternion[ok] - q_ref[ok])) <= 1e-12
    # Scored the BROAD way against the optical reference.
    q_opt = columns(d, "qw", "qx", "qy", "qz")
    mask = (d["movement"] == 1) & np.isfinite(q_opt).all(axis=1)
    total, heading, incl = azimuth.eval.errors(out.quaternion, q_opt, frame="enu").rmse_deg(mask)
    assert total < 3.0


def test_streaming_and_batch_agree():
    sim = azimuth.simulate("random-motion", seed=3, duration=20)
    batch = azimuth.Filter("qkf", rate=sim.rate).update_batch(sim.gyr, sim.acc, sim.mag)
    f = azimuth.Filter("qkf", rate=sim.rate)
    q = np.array([(f.update(sim.gyr[k], sim.acc[k], sim.mag[k]), f.quaternion)[1] for k in range(len(sim.t))])
    assert np.array_equal(q, batch.quaternion)
    assert f.status == batch.flags(len(sim.t) - 1)
    assert isinstance(f.status, azimuth.Status)
    # A second batch continues where the first stopped, as one would.
    g = azimuth.Filter("qkf", rate=sim.rate)
    half = len(sim.t) // 2
    g.update_batch(sim.gyr[:half], sim.acc[:half], sim.mag[:half])
    rest = g.update_batch(sim.gyr[half:], sim.acc[half:], sim.mag[half:])
    assert np.array_equal(rest.quaternion, batch.quaternion[half:])


def test_the_filter_tracks_a_simulated_truth_in_both_frames():
    sim = azimuth.simulate("random-motion", seed=4, duration=60)
    for frame in ("ned", "enu"):
        out = azimuth.Filter("qkf", rate=sim.rate, frame=frame).update_batch(sim.gyr, sim.acc, sim.mag)
        e = azimuth.eval.errors(out.quaternion, sim.q_nb, frame="ned", est_frame=frame)
        total, heading, incl = e.rmse_deg(sim.t > 10)
        assert total < 1.0, frame


def test_nan_samples_are_flagged_not_dropped():
    sim = azimuth.simulate("random-motion", seed=5, duration=5)
    acc = sim.acc.copy()
    acc[200] = np.nan
    out = azimuth.Filter("qkf", rate=sim.rate).update_batch(sim.gyr, acc, sim.mag)
    assert len(out.quaternion) == len(sim.t)
    assert out.flags(200) & azimuth.Status.ACC_MISSING
    assert np.isfinite(out.quaternion[200]).all()
    assert out.flags(0) & azimuth.Status.INITIALISED


def test_bad_input_raises_value_errors_naming_the_argument():
    f = azimuth.Filter("qkf", rate=100.0)
    good = np.zeros((5, 3))
    with pytest.raises(ValueError, match="gyr: expected shape"):
        f.update_batch(np.zeros((5, 2)), good)
    with pytest.raises(ValueError, match="acc: expected 5 rows"):
        f.update_batch(good, np.zeros((4, 3)))
    with pytest.raises(ValueError, match="mag: expected numbers"):
        f.update_batch(good, good, np.array([["a", "b", "c"]] * 5))
    with pytest.raises(ValueError, match="t: time goes backwards"):
        f.update_batch(good, good, t=np.array([0, 1, 2, 1.5, 3.0]))
    with pytest.raises(ValueError, match="no parameter 'nope'"):
        azimuth.Filter("qkf", nope=1)
    with pytest.raises(ValueError, match="declination_deg"):
        azimuth.Filter("qkf", declination_deg=1e308)
    with pytest.raises(ValueError, match="unknown filter"):
        azimuth.Filter("vqf")
    no_rate = azimuth.Filter("qkf")
    no_rate.update([0, 0, 0], [0, 0, -9.8])  # the first sample needs no dt
    with pytest.raises(ValueError, match="dt is required"):
        no_rate.update([0, 0, 0], [0, 0, -9.8])
    with pytest.raises(ValueError, match="give t or dt, or a rate"):
        azimuth.Filter("qkf").update_batch(good, good)


def test_help_lists_every_parameter_with_unit_and_default():
    doc = azimuth.Filter.__doc__
    for f in azimuth.filters():
        assert f["name"] in doc
        for p in f["params"]:
            assert p["name"] in doc
    assert "gyr_noise_deg = 0.007 deg/s/sqrt(Hz)" in doc


def test_fits_recover_the_simulated_sensors():
    mag = azimuth.simulate("mag-turntable", seed=1)
    fit = azimuth.calib.error_separation(mag.mag_raw, mag.platform_deg, dip_deg=60, field_uT=50)
    truth = mag.truth
    assert np.allclose(fit["k"], truth["mag_k"], rtol=1e-3)
    assert np.allclose(fit["b"], truth["mag_b"], atol=0.5)
    acc = azimuth.simulate("accel-six-position", seed=1)
    a = azimuth.calib.accelerometer_six_position(acc.acc_raw, acc.position)
    assert np.allclose(a["linear"]["M"], truth["acc"]["M"], rtol=0, atol=1e-6)  # 0.06 % of the diagonal
    assert np.allclose(a["linear"]["o"], truth["acc"]["o"], atol=5e-3)
    gyr = azimuth.simulate("gyro-rates", seed=1)
    g = azimuth.calib.gyroscope_rates(gyr.gyr_raw, gyr.rate_dps, gyr.axis)
    assert g["runs"] == 18
    assert np.allclose(g["linear"]["M"], truth["gyr"]["M"], rtol=0, atol=2e-6)
    assert np.allclose(g["linear"]["o"], truth["gyr"]["o"], atol=1e-3)
    free = azimuth.simulate("mag-free-rotation", seed=1)
    for method in (azimuth.calib.ellipsoid, azimuth.calib.traditional):
        m = method(free.mag_raw, field_uT=50)
        corrected = free.mag_raw @ np.asarray(m["linear"]["M"]).T + m["linear"]["o"]
        assert abs(np.median(np.linalg.norm(corrected, axis=1)) - 50) < 1.0
    with pytest.raises(ValueError):
        azimuth.calib.error_separation(np.zeros((3, 3)), np.zeros((3, 3)))


def test_calibration_file_round_trip_with_the_command_line(tmp_path):
    session = tmp_path / "gyro.csv"
    cal_file = tmp_path / "cal.json"
    subprocess.run([CLI, "simulate", "gyro-rates", "-o", str(session)], check=True, capture_output=True)
    subprocess.run([CLI, "calibrate", "gyro", str(session), "-o", str(cal_file)], check=True,
                   capture_output=True)
    cal = azimuth.Calibration.load(str(cal_file))
    sim = azimuth.simulate("gyro-rates", seed=1)
    fit = azimuth.calib.gyroscope_rates(sim.gyr_raw, sim.rate_dps, sim.axis)
    assert np.allclose(np.asarray(cal.document["gyroscope"]["M"]), fit["linear"]["M"], rtol=1e-9)
    gyr, acc, mag = cal.apply(gyr=sim.gyr_raw[:10])
    assert acc is None and mag is None
    assert np.allclose(gyr, sim.gyr_raw[:10] @ np.asarray(fit["linear"]["M"]).T + fit["linear"]["o"])
    out = tmp_path / "again.json"
    cal.with_fit(azimuth.calib.accelerometer_six_position(
        azimuth.simulate("accel-six-position").acc_raw,
        azimuth.simulate("accel-six-position").position)).save(str(out))
    again = azimuth.Calibration.load(str(out))
    assert "accelerometer" in again.document and "gyroscope" in again.document
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"schema": "azimuth-calibration", "version": 4294967297}))
    with pytest.raises(ValueError, match="bad.json"):
        azimuth.Calibration.load(str(bad))


def test_mounting_the_same_as_the_command_line(tmp_path):
    # azimuth.axes follows --mag-axes: body x = sensor y, body y = sensor x, body z = -sensor z.
    r = azimuth.axes("y,x,-z")
    assert np.array_equal(r @ np.array([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0])
    assert np.allclose(azimuth.axes("rpy_deg:0,0,90"), azimuth.axes("-y,x,z"), atol=1e-12)
    with pytest.raises(ValueError, match="mirror image"):
        azimuth.axes("y,x,z")
    # A file written by `calibrate mount` and one by Calibration.with_mounting apply alike, and as
    # fuse applies them (after the model).
    cli_file = tmp_path / "mount.json"
    subprocess.run([CLI, "calibrate", "mount", "--mag-axes", "y,x,-z", "-o", str(cli_file)],
                   check=True, capture_output=True)
    from_cli = azimuth.Calibration.load(str(cli_file))
    ours = azimuth.Calibration().with_mounting(mag="y,x,-z")
    assert ours.document["mounting"]["magnetometer"] == "y,x,-z"
    raw = np.array([[1.0, 2.0, 3.0], [-4.0, 5.0, 6.5]])
    for cal in (from_cli, ours):
        gyr, _, mag = cal.apply(gyr=raw, mag=raw)
        assert np.array_equal(gyr, raw)
        assert np.array_equal(mag, raw[:, [1, 0, 2]] * [1, 1, -1])
    with pytest.raises(ValueError, match="mirror image"):
        azimuth.Calibration().with_mounting(mag="x,y,-z")


def test_errors_the_broad_way():
    q_ref = np.tile([1.0, 0, 0, 0], (3, 1))
    h = np.radians(10)
    q_est = np.array([[np.cos(h / 2), 0, 0, np.sin(h / 2)],   # 10 deg about the vertical
                      [np.cos(h / 2), np.sin(h / 2), 0, 0],   # 10 deg of tilt
                      [1.0, 0, 0, 0]])
    e = azimuth.eval.errors(q_est, q_ref)
    assert np.allclose(np.degrees(e.heading), [10, 0, 0], atol=1e-9)
    assert np.allclose(np.degrees(e.inclination), [0, 10, 0], atol=1e-9)
    assert np.allclose(np.degrees(e.total), [10, 10, 0], atol=1e-9)
    with pytest.raises(ValueError, match="q_ref"):
        azimuth.eval.errors(q_est, q_ref[:2])


def test_wmm_official_test_values():
    """The model against NOAA's WMM2025 test values (data/wmm/), to their printed precision."""
    import csv
    import pathlib
    path = pathlib.Path(__file__).resolve().parents[2] / "data" / "wmm" / "WMM2025_TEST_VALUES.csv"
    rows = list(csv.DictReader(open(path)))
    assert len(rows) == 12
    for r in rows:
        f = azimuth.wmm(float(r["lat_deg"]), float(r["lon_deg"]), float(r["height_km"]) * 1000,
                        float(r["year"]))
        for k in ("x_nT", "y_nT", "z_nT", "h_nT", "f_nT"):
            assert abs(f[k] - float(r[k])) <= 0.05 + 1e-9, (r, k, f[k])
        assert abs(f["declination_deg"] - float(r["d_deg"])) <= 0.005 + 1e-9
        assert abs(f["inclination_deg"] - float(r["i_deg"])) <= 0.005 + 1e-9
    with pytest.raises(ValueError, match="lat_deg"):
        azimuth.wmm(float("nan"), 0.0)


def test_a_printed_fit_shows_its_model_not_the_file_it_carries():
    free = azimuth.simulate("mag-free-rotation", seed=1)
    fit = azimuth.calib.ellipsoid(free.mag_raw, field_uT=50)
    assert isinstance(fit, azimuth.Fit) and isinstance(fit, dict)
    text = repr(fit)
    assert text.startswith("Fit({") and "'linear'" in text
    assert "_json" not in text and "schema" not in text
    assert "k_std" not in fit, "the ellipsoid fit computes no standard errors"
    assert "magnetometer" in azimuth.Calibration().with_fit(fit).document  # still carried


EXAMPLE_SCRIPT = SOURCE / "examples" / "compare_filters.py"


def test_the_example_scores_and_plots_as_its_docstring_says(tmp_path):
    import sys
    png = tmp_path / "errors.png"
    r = subprocess.run([sys.executable, str(EXAMPLE_SCRIPT), str(EXAMPLE), "-o", str(png)],
                       capture_output=True, text=True)
    try:
        import matplotlib  # noqa: F401
    except ModuleNotFoundError:
        assert r.returncode != 0 and "the plot needs matplotlib" in r.stderr, r.stderr
    else:
        assert r.returncode == 0, r.stderr
        assert png.stat().st_size > 10000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"wrote {png}" in r.stdout
    assert "qkf: RMSE total" in r.stdout or r.returncode != 0
    scores = subprocess.run([sys.executable, str(EXAMPLE_SCRIPT), str(EXAMPLE), "--no-plot",
                             "-o", str(tmp_path / "none.png")], capture_output=True, text=True)
    assert scores.returncode == 0, scores.stderr
    assert "  madgwick: RMSE total" in scores.stdout and "qkf: RMSE total" in scores.stdout
    assert not (tmp_path / "none.png").exists()


def test_one_filter_shared_by_threads_is_never_torn():
    """Issue 26.8: update_batch runs without the GIL; a second thread's batch, update or reset on
    the same Filter waits for it (before: quaternions 4 deg off with |q| - 1 = 4.6e-4, and a
    reset during a batch crashed the interpreter)."""
    import threading
    d = load_csv(EXAMPLE)
    gyr, acc, mag = (columns(d, f"{s}_x", f"{s}_y", f"{s}_z") for s in ("gyr", "acc", "mag"))
    gyr, acc, mag = (np.tile(x, (20, 1)) for x in (gyr, acc, mag))  # 40 000 rows
    f = azimuth.Filter("qkf", rate=100.0)
    alone = azimuth.Filter("qkf", rate=100.0).update_batch(gyr, acc, mag).quaternion
    outputs, errors = [], []

    def batch():
        try:
            outputs.append(f.update_batch(gyr, acc, mag).quaternion)
        except Exception as e:  # noqa: BLE001 (any error fails the test below)
            errors.append(e)

    def resets():
        try:
            for _ in range(200):
                f.reset()
                _ = f.quaternion
        except Exception as e:  # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=batch) for _ in range(3)] + [threading.Thread(target=resets)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    assert len(outputs) == 3
    for q in outputs:
        ok = np.isfinite(q).all(axis=1)
        assert np.abs(np.linalg.norm(q[ok], axis=1) - 1).max() < 1e-9
    # A batch that ran after a reset, or first, is the filter alone on the same rows, exactly.
    f.reset()
    assert np.array_equal(f.update_batch(gyr, acc, mag).quaternion, alone, equal_nan=True)


def test_an_allocation_failure_is_a_memory_error():
    class Boom:
        def __array__(self, dtype=None, copy=None):
            raise MemoryError("simulated allocation failure")

    f = azimuth.Filter("qkf", rate=100.0)
    with pytest.raises(MemoryError):
        f.update_batch(Boom(), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="gyr: expected numbers"):
        f.update_batch("not numbers", np.zeros((3, 3)))


def test_wmm_says_a_height_outside_the_model_is_outside_its_validity():
    assert azimuth.wmm(48.0, 11.0, 0.0, 2026.0)["in_validity"]
    assert not azimuth.wmm(48.0, 11.0, -7000e3, 2026.0)["in_validity"]  # 7000 km down
    assert not azimuth.wmm(48.0, 11.0, 2000e3, 2026.0)["in_validity"]


def test_noise_parameters_from_calibrate_noise(tmp_path):
    rest = tmp_path / "rest.csv.gz"
    cal_file = tmp_path / "noise.json"
    subprocess.run([CLI, "simulate", "zoo-rest", "--member", "3", "--duration", "120", "-o",
                    str(rest)], check=True, capture_output=True)
    subprocess.run([CLI, "calibrate", "noise", str(rest), "-o", str(cal_file)], check=True,
                   capture_output=True)
    params = azimuth.Calibration.load(str(cal_file)).noise_parameters()
    # Member 3's gyro: 0.003947 deg/s/sqrt(Hz) (azimuth simulate zoo-rest says so).
    assert abs(params["gyr_noise_deg"] / 0.003947 - 1) < 0.1
    f = azimuth.Filter("qkf", rate=100.0, **params)
    assert abs(f.parameters["gyr_noise_deg"] - params["gyr_noise_deg"]) < 1e-12
    assert azimuth.Calibration().noise_parameters() == {}


def test_outputs_under_the_names_fuse_writes(tmp_path):
    raw = tmp_path / "raw.csv"
    truth = tmp_path / "truth.csv"
    out = tmp_path / "out.csv"
    subprocess.run([CLI, "simulate", "random-motion", "--duration", "10", "-o", str(raw),
                    "--truth", str(truth)], check=True, capture_output=True)
    subprocess.run([CLI, "fuse", str(truth), "--outputs", "all", "-o", str(out)], check=True,
                   capture_output=True)
    rec = np.genfromtxt(truth, delimiter=",", names=True)
    cli = np.genfromtxt(out, delimiter=",", names=True)
    gyr = np.column_stack([rec["gyr_x"], rec["gyr_y"], rec["gyr_z"]])
    acc = np.column_stack([rec["acc_x"], rec["acc_y"], rec["acc_z"]])
    mag = np.column_stack([rec["mag_x"], rec["mag_y"], rec["mag_z"]])
    f = azimuth.Filter("qkf")
    res = f.update_batch(gyr, acc, mag, t=rec["t_s"])
    for name in ("gravity", "lin_acc", "lin_acc_n", "hard_iron"):
        ours = getattr(res, name)
        theirs = np.column_stack([cli[f"{name}_{a}"] for a in "xyz"])
        assert np.allclose(ours[5:], theirs[5:], atol=1e-5), name
    assert np.allclose(np.degrees(res.tilt_sigma[5:]), cli["tilt_sigma_deg"][5:], atol=1e-5)
    assert np.array_equal(res.mag_disturbed, cli["mag_disturbed"] == 1)
    # gravity + lin_acc is the accelerometer; streaming gives the last row's values.
    assert np.allclose(res.gravity[5:] + res.lin_acc[5:], acc[5:], atol=1e-9)
    g = azimuth.Filter("qkf")
    assert np.all(np.isnan(g.gravity))
    for k in range(len(rec)):
        g.update(gyr[k], acc[k], mag[k], dt=None if k == 0 else rec["t_s"][k] - rec["t_s"][k - 1])
    assert np.allclose(g.lin_acc_n, res.lin_acc_n[-1])
    assert g.tilt_sigma == pytest.approx(res.tilt_sigma[-1])
    assert g.mag_disturbed is False


def test_merge_sensors_as_fuse_merges_the_files(tmp_path):
    raw = tmp_path / "raw.csv"
    truth = tmp_path / "truth.csv"
    subprocess.run([CLI, "simulate", "random-motion", "--duration", "10", "-o", str(raw),
                    "--truth", str(truth)], check=True, capture_output=True)
    rec = np.genfromtxt(truth, delimiter=",", names=True)
    t_ns = 1735689600123456789 + np.round(rec["t_s"] * 1e9).astype(np.int64)
    gyr = np.column_stack([rec["gyr_x"], rec["gyr_y"], rec["gyr_z"]])
    acc = np.column_stack([rec["acc_x"], rec["acc_y"], rec["acc_z"]])
    mag = np.column_stack([rec["mag_x"], rec["mag_y"], rec["mag_z"]])
    ia, im = np.arange(21, len(rec), 2), np.arange(41, len(rec), 4)
    files = {"Gyroscope.csv": (t_ns, gyr), "Accelerometer.csv": (t_ns[ia], acc[ia]),
             "Magnetometer.csv": (t_ns[im], mag[im])}
    folder = tmp_path / "rec"
    folder.mkdir()
    for name, (t, v) in files.items():
        with open(folder / name, "w") as fh:
            fh.write("time,x,y,z\n")
            for k in range(len(t)):
                fh.write(f"{t[k]},{v[k, 0]!r},{v[k, 1]!r},{v[k, 2]!r}\n")
    out = tmp_path / "out.csv"
    subprocess.run([CLI, "fuse", str(folder), "--time-unit", "ns", "--digits", "17", "-o",
                    str(out)], check=True, capture_output=True)
    cli = np.genfromtxt(out, delimiter=",", names=True)
    m = azimuth.merge_sensors(t_ns, gyr, t_ns[ia], acc[ia], t_ns[im], mag[im], time_unit="ns")
    assert m.origin == "1735689600123456789 ns"
    assert np.allclose(m.t, cli["t_s"], atol=1e-9)
    assert np.all(np.isnan(m.acc[:20])) and np.all(np.isfinite(m.acc[21:]))
    res = azimuth.Filter("qkf").update_batch(m.gyr, m.acc, m.mag, t=m.t)
    q_cli = np.column_stack([cli["qw"], cli["qx"], cli["qy"], cli["qz"]])
    ok = np.isfinite(q_cli[:, 0])
    assert np.allclose(res.quaternion[ok], q_cli[ok], atol=1e-9)
    with pytest.raises(ValueError, match="time goes backwards"):
        azimuth.merge_sensors(t_ns[::-1], gyr, t_ns, acc)


def test_smooth_is_fuse_offline_and_needs_the_whole_recording(tmp_path):
    d = load_csv(EXAMPLE)
    g, a, m = (columns(d, p + "_x", p + "_y", p + "_z") for p in ("gyr", "acc", "mag"))
    f = azimuth.Filter("qkf", frame="enu")
    s = f.smooth(g, a, m, t=d["t_s"])
    out = tmp_path / "off.csv"
    subprocess.run([CLI, "fuse", str(EXAMPLE), "--offline", "--frame", "enu", "--digits", "17",
                    "-o", str(out)], check=True, capture_output=True)
    ref = load_csv(out)
    q_ref = columns(ref, "qw", "qx", "qy", "qz")
    assert np.max(np.abs(s.quaternion - q_ref)) <= 1e-12
    assert np.array_equal(s.status, ref["status"].astype(np.uint32))
    assert np.allclose(np.degrees(s.tilt_sigma), ref["tilt_sigma_deg"], rtol=1e-5)
    # Never less certain than the online filter, and the filter itself untouched.
    online = azimuth.Filter("qkf", frame="enu").update_batch(g, a, m, t=d["t_s"])
    assert np.all(s.tilt_sigma[10:] <= online.tilt_sigma[10:] * (1 + 1e-3))
    assert np.isnan(f.quaternion).all()
    with pytest.raises(ValueError, match="whole recording"):
        azimuth.Filter("qkf-offline").update(g[0], a[0], m[0], dt=0.01)
    with pytest.raises(ValueError, match="cannot be smoothed"):
        azimuth.Filter("ekf").smooth(g, a, m, t=d["t_s"])
