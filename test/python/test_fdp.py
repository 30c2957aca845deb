# SPDX-License-Identifier: BSD-3-Clause
"""parakin.fdp and fdp_batch against the C++ results: every sensing case on seeded random
reachable configurations (the truth among the modes, every mode consistent), the `parakin
fdp` tool's answers to the same input (PARAKIN_CLI), batch against single calls, the 3-4 form."""

import json
import os
import subprocess
import threading

import numpy as np
import pytest
from conftest import CASES, MODELS_DIR, TEST_POSE, TEST_Q, pose_distance, random_configuration, random_sensing

import parakin

SAMPLES = 25


def check_modes(model, result, q, sensed):
    """Every mode closes the loop: its joints reach its points, its pose carries the
    attachment points there, its sensed joints are the input."""
    for k in range(len(result)):
        assert np.allclose(parakin.branch_ends(model, result.joints[k]), result.points[k], atol=1e-8)
        assert np.allclose(parakin.platform_pose(model, result.points[k]), result.poses[k], atol=1e-8)
        assert np.allclose(result.joints[k][sensed], np.asarray(q)[sensed], atol=0)


@pytest.mark.parametrize("case", CASES)
def test_every_case_finds_the_truth(example, case):
    rng = np.random.default_rng(20261222 + list(CASES).index(case))
    for _ in range(SAMPLES):
        T, q = random_configuration(example, rng)
        sensed = random_sensing(CASES[case], rng)
        result = parakin.fdp(example, q, sensed)
        assert result.sensing_case == case
        assert result.status == "ok", (case, q.tolist(), sensed.tolist())
        check_modes(example, result, q, sensed)
        assert min(pose_distance(P, T) for P in result.poses) < 1e-6


def test_test_vector_has_four_modes(example):
    result = parakin.fdp(example, TEST_Q, "111/110/001")
    assert (result.sensing_case, result.status, len(result)) == ("3-2-1", "ok", 4)
    assert pose_distance(result.poses[1], TEST_POSE) < 1e-6


@pytest.mark.skipif(not os.access(os.environ.get("PARAKIN_CLI", ""), os.X_OK), reason="the parakin tool is not built")
def test_same_answers_as_the_cli(example):
    rng = np.random.default_rng(7)
    inputs = []
    for case in CASES.values():
        for _ in range(10):
            _, q = random_configuration(example, rng)
            inputs.append((q, random_sensing(case, rng)))
    text = "".join(json.dumps({"joints": q.tolist(), "sensed": s.astype(int).tolist()}) + "\n" for q, s in inputs)
    out = subprocess.run([os.environ["PARAKIN_CLI"], "fdp", "--model", "example"], input=text, capture_output=True,
                         text=True, check=True).stdout.splitlines()
    assert len(out) == len(inputs)
    for (q, s), line in zip(inputs, out):
        cli = json.loads(line)
        py = parakin.fdp(example, q, s, miss_tolerance=cli["miss_tolerance"])  # the tool's: 1e-6 of the size
        assert (py.sensing_case, py.status, len(py)) == (cli["case"], cli["status"], len(cli["solutions"]))
        for k, sol in enumerate(cli["solutions"]):
            assert np.allclose(py.poses[k][:3, 3], sol["position"], atol=1e-12)
            assert np.allclose(parakin.rpy(py.poses[k]), sol["rpy"], atol=1e-12)
            assert np.allclose(py.joints[k], sol["joints"], atol=1e-12)
            assert py.approximate[k] == sol["approximate"]


def random_batch(model, rng, n):
    q = np.empty((n, 3, 3))
    sensed = np.empty((n, 3, 3), dtype=bool)
    for k in range(n):
        _, q[k] = random_configuration(model, rng)
        sensed[k] = random_sensing(list(CASES.values())[k % len(CASES)], rng)
    return q, sensed


def test_batch_equals_single_calls(example):
    rng = np.random.default_rng(11)
    q, sensed = random_batch(example, rng, 120)
    q[5][sensed[5]] = np.nan  # invalid input in the middle
    batch = parakin.fdp_batch(example, q, sensed)
    assert len(batch) == 120 and batch.offsets[0] == 0 and batch.offsets[-1] == len(batch.poses)
    for k in range(120):
        single = parakin.fdp(example, q[k], sensed[k])
        rows = batch.modes(k)
        assert parakin.FDP_STATUS[batch.status[k]] == single.status
        assert parakin.SENSING_CASES[batch.sensing[k]] == single.sensing_case
        assert batch.counts[k] == len(single)
        for name in ("poses", "points", "joints", "residuals", "approximate"):
            assert np.array_equal(getattr(batch, name)[rows], getattr(single, name)), name
    assert parakin.FDP_STATUS[batch.status[5]] == "invalid input"


def test_batch_with_one_pattern_and_threads(example):
    rng = np.random.default_rng(12)
    q, _ = random_batch(example, rng, 60)
    expected = parakin.fdp_batch(example, q, "111/110/001")
    results = [None] * 4

    def solve(k):
        results[k] = parakin.fdp_batch(example, q, "111/110/001")

    threads = [threading.Thread(target=solve, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in results:
        assert np.array_equal(r.poses, expected.poses) and np.array_equal(r.offsets, expected.offsets)


def test_four_branch_eight_modes():
    model = parakin.FourBranchModel.from_file(os.path.join(MODELS_DIR, "four-branch-eight-modes.yaml"))
    q = np.array([[0, 0.7, -1.1], [0, 0.7, -1.1], [0, -0.4, 0.9], [0, 1.3, 0.2]])
    result = parakin.fdp_four(model, q, "011/011/011/011")
    assert (result.method, result.status, len(result)) == ("concurrent", "ok", 8)
    for k in range(len(result)):
        assert np.allclose(parakin.branch_ends(model, result.joints[k]), result.points[k], atol=1e-7)
        assert np.allclose(result.points[k][0], result.points[k][1], atol=1e-7)
    batch = parakin.fdp_four_batch(model, np.stack([q, q]), "011/011/011/011")
    assert list(batch.counts) == [8, 8]
    assert np.array_equal(batch.poses[batch.modes(1)], result.poses)


def test_invalid_sensing_and_input(example):
    assert parakin.fdp(example, TEST_Q, "111/110/000").status == "invalid sensing"
    q = TEST_Q.copy()
    q[0, 0] = np.inf
    assert parakin.fdp(example, q, "111/110/001").status == "invalid input"
    q[1, 2] = np.nan  # unsensed: ignored
    q[0, 0] = TEST_Q[0, 0]
    assert len(parakin.fdp(example, q, "111/110/001")) == 4


def test_miss_tolerance_accepts_noisy_readings(example):
    q = TEST_Q + np.array([[1e-4, 0, 0], [0, 0, 0], [0, 0, 0]])
    assert parakin.fdp(example, q, "111/111/111").status == "no solution"
    tol = parakin.miss_tolerance_for_noise(example, 1e-4)
    noisy = parakin.fdp(example, q, "111/111/111", miss_tolerance=tol)
    assert noisy.status == "ok" and noisy.approximate[0]
