# SPDX-License-Identifier: BSD-3-Clause
"""The estimation pipeline over counts arrays (Estimator: run against step, the pose against
the simulated truth, a fault set aside), logs to and from NumPy and CSV, simulate and
calibrate through the compiled library."""

import numpy as np
import pytest

import parakin

RATE = 1000.0


@pytest.fixture
def rsi():
    return parakin.Model.builtin("rsi-nominal")


def trajectory(model, n=1500, seed=1):
    """A smooth seeded path about the RSI rest pose at 1 kHz: (poses (n, 4, 4), q (n, 3, 3))."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / RATE
    amp, freq, phase = rng.uniform(0.05, 0.3, 6), rng.uniform(0.2, 0.8, 6), rng.uniform(0, 2 * np.pi, 6)
    amp[3:] *= 0.5  # radians
    poses, qs = np.empty((n, 4, 4)), np.empty((n, 3, 3))
    previous = None
    for k in range(n):
        x = amp * np.sin(2 * np.pi * freq * t[k] + phase)
        poses[k] = parakin.pose(x[3:], (x[0], x[1], -2.666 + x[2]))
        sols = parakin.ik(model, poses[k])
        assert all(len(s) for s in sols), "trajectory out of reach"
        qs[k] = [s[0] if previous is None else s[np.argmin(np.linalg.norm(s - previous[i], axis=1))]
                 for i, s in enumerate(sols)]
        previous = qs[k]
    return poses, qs


def noisy_log(model, q, noise=0.7, seed=2):
    counts = parakin.counts_from_joints(model, q)
    rng = np.random.default_rng(seed)
    wired = np.isfinite(counts)
    counts[wired] = np.round(counts[wired] + rng.normal(0, noise, wired.sum()))
    counts[:, 27:32] = 2048  # switches released
    return parakin.Log(counts, t_s=np.arange(len(q)) / RATE)


def test_run_tracks_the_truth_and_equals_step(rsi):
    poses, q = trajectory(rsi)
    log = noisy_log(rsi, q)
    out = parakin.Estimator(rsi).run(log)
    assert out["T_0E"].shape == (len(q), 4, 4) and out["flags"].dtype == np.int64
    valid = (out["flags"] & parakin.FLAGS["pose_valid"]) != 0
    assert valid[10:].all()
    error = np.linalg.norm(out["T_0E"][10:, :3, 3] - poses[10:, :3, 3], axis=1)
    assert error.max() < 0.02  # inch: 0.7-count noise through a five-sample average
    assert (out["mode"][10:] == parakin.FAULT_MODES.index("nominal")).mean() > 0.99
    stepper = parakin.Estimator(rsi)
    steps = [stepper.step(log.counts[k], log.t_s[k]) for k in range(len(q))]
    assert np.array_equal(np.array([s["T_0E"] for s in steps]), out["T_0E"])
    assert steps[-1]["mode"] in parakin.FAULT_MODES and isinstance(steps[-1]["fresh"], bool)


def test_a_biased_sensor_is_set_aside(rsi):
    _, q = trajectory(rsi, n=800)
    log = noisy_log(rsi, q)
    counts = log.counts.copy()
    counts[400:, 22] += 150  # branch B's second pot
    out = parakin.Estimator(rsi).run(parakin.Log(counts, log.t_s))
    assert (out["isolated_channel"][450:] == 22).mean() > 0.9
    assert ((out["flags"][450:] & parakin.FLAGS["degraded"]) != 0).all()


def test_settings_are_checked(rsi):
    assert parakin.Settings(noise_counts=1.5).noise_counts == 1.5
    with pytest.raises(ValueError, match="filter_window: 40 is not in 1..32"):
        parakin.Estimator(rsi, parakin.Settings(filter_window=40))
    with pytest.raises(AttributeError):
        parakin.Settings(no_such_setting=1)


def test_logs_round_trip_through_csv(rsi, tmp_path):
    sim = parakin.simulate(rsi, poses=12, seed=4)
    assert sim.counts.shape == (12, 32) and sim.joints.shape == (12, 3, 3) and sim.poses.shape == (12, 4, 4)
    assert np.isnan(sim.counts[0, 0]) and sim.status[0, 18] == 1
    path = str(tmp_path / "sim.csv")
    sim.save(path)
    back = parakin.load_log(path)
    assert np.array_equal(back.status, sim.status)
    assert np.allclose(back.counts[:, 18:32], sim.counts[:, 18:32], rtol=0, atol=0)
    assert np.allclose(back.t_s, sim.t_s)
    fixture = parakin.simulate(rsi, fixture=True, seed=4)
    assert fixture.fixture.shape == (len(fixture), 6)
    with pytest.raises(parakin.CountsLogError, match=r"bad\.csv:1"):
        (tmp_path / "bad.csv").write_text("time_s,ch18\n")
        parakin.load_log(str(tmp_path / "bad.csv"))
    with pytest.raises(ValueError, match="give one of poses=N"):
        parakin.simulate(rsi)
    with pytest.raises(ValueError, match="no sensors wired"):
        parakin.simulate(parakin.Model.builtin("example"), poses=3)


@pytest.mark.skipif(not parakin.HAVE_CALIBRATION, reason="built without Ceres")
def test_calibrate_recovers_a_perturbed_device(rsi):
    truth = parakin.Model(rsi)
    truth["offset_A1"] += 0.02
    truth["gain_B2"] *= 1.01
    truth["h_C"] += 0.03
    log = parakin.simulate(truth, poses=60, seed=9)
    result = parakin.calibrate(rsi, log, level="original")
    assert result["converged"], result["message"]
    assert result["final_cost"] < 0.01 * result["initial_cost"]
    assert abs(result["model"]["offset_A1"] - truth["offset_A1"]) < abs(rsi["offset_A1"] - truth["offset_A1"])
    assert np.abs(result["errors_after"]).max() < np.abs(result["errors_before"]).max()
    with pytest.raises(parakin.CalibrationError):
        parakin.calibrate(rsi, parakin.Log(np.full((3, 32), np.nan)))
    with pytest.raises(ValueError, match="level: expected original, improved or complete"):
        parakin.calibrate(rsi, log, level="best")
