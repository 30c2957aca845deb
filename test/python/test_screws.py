# SPDX-License-Identifier: BSD-3-Clause
"""Screws from Python: the conditioning index (single, batch, the wrench system's analysis),
velocity and statics round trips, branch Jacobians against finite differences."""

import numpy as np
import pytest
from conftest import random_configuration

import parakin

LAYOUTS = ("111/111/111", "111/110/100", "110/110/110")


@pytest.mark.parametrize("layout", LAYOUTS)
def test_conditioning_index_single_batch_and_analysis(example, layout):
    rng = np.random.default_rng(5)
    q = np.stack([random_configuration(example, rng)[1] for _ in range(30)])
    batch = parakin.conditioning_index(example, q, layout)
    assert batch.shape == (30,)
    for k in range(30):
        single = parakin.conditioning_index(example, q[k], layout)
        assert single == batch[k] and 0 <= single <= 1
        ws = parakin.wrench_system(example, q[k], layout)
        assert abs(ws.index - single) < 1e-6
        assert ws.rank == 6 and ws.twists.shape == (0, 6)
        assert ws.lines.shape[0] == 6 and len(ws.labels) == ws.lines.shape[1]


def test_velocity_and_statics_round_trips(example):
    rng = np.random.default_rng(6)
    for _ in range(20):
        _, q = random_configuration(example, rng)
        twist = rng.normal(size=6)
        qdot = parakin.inverse_velocity(example, q, twist)
        assert np.allclose(parakin.forward_velocity(example, q, qdot, "111/111/111"), twist, atol=1e-7)
        assert np.allclose(parakin.forward_velocity(example, q, qdot, "111/110/100"), twist, atol=1e-7)
        wrench = rng.normal(size=6)
        tau = parakin.inverse_statics(example, q, "111/110/100", wrench)
        assert np.all(tau[[1, 2, 2], [2, 1, 2]] == 0)
        assert np.allclose(parakin.forward_statics(example, q, "111/110/100", tau), wrench, atol=1e-7)


def test_branch_jacobian_is_the_derivative_of_the_branch_end(example):
    rng = np.random.default_rng(8)
    _, q = random_configuration(example, rng)
    h = 1e-6
    for i in range(3):
        J = parakin.branch_jacobian(example, i, q[i])
        for j in range(3):
            dq = np.zeros(3)
            dq[j] = h
            fd = (parakin.branch_end(example, i, q[i] + dq) - parakin.branch_end(example, i, q[i] - dq)) / (2 * h)
            assert np.allclose(J[:, j], fd, atol=1e-7)
        screws = parakin.branch_screws(example, i, q[i])
        assert np.array_equal(screws["jacobian"], J) and screws["screws"].shape == (6, 6)


def test_layout_errors(example):
    with pytest.raises(ValueError, match="invalid layout"):
        parakin.forward_statics(example, np.zeros((3, 3)), "111/000/111", np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"inverse_velocity: twist: expected shape \(6,\)"):
        parakin.inverse_velocity(example, np.zeros((3, 3)), np.zeros(5))
