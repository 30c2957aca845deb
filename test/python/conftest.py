# SPDX-License-Identifier: BSD-3-Clause
"""Shared helpers of the parakin Python tests: models, and seeded random reachable
configurations for every sensing case (poses about the thesis's test pose, joints from the
inverse displacement, sensed joints drawn at random for the case's counts)."""

import os

import numpy as np
import pytest

import parakin

MODELS_DIR = os.path.join(os.path.dirname(__file__), "..", "..", "models")
# The thesis's test vector (Tables 2.6/2.7): rpy (-0.3, 0.1, 0.2), p (0.5, -0.1, 0.3) in.
TEST_Q = np.array([[1.473550925, -2.203317106, 1.813900369],
                   [1.365411446, -2.159415481, 1.601548489],
                   [1.512361271, -2.431260684, 1.638358332]])
TEST_POSE = parakin.pose((-0.3, 0.1, 0.2), (0.5, -0.1, 0.3))
# Sensed-joint counts per branch of every three-branch sensing case.
CASES = {"3-3-3": (3, 3, 3), "3-3-2": (3, 3, 2), "3-3-1": (3, 3, 1), "3-2-2": (3, 2, 2), "3-2-1": (3, 2, 1),
         "2-2-2": (2, 2, 2)}


@pytest.fixture
def example():
    return parakin.Model.builtin("example")


def random_pose(rng, centre=TEST_POSE, angle=0.3, reach=0.5):
    rpy = parakin.rpy(centre) + rng.uniform(-angle, angle, 3)
    return parakin.pose(rpy, centre[:3, 3] + rng.uniform(-reach, reach, 3))


def random_configuration(model, rng):
    """(pose, q): a random reachable pose and one random joint solution per branch."""
    while True:
        T = random_pose(rng)
        solutions = parakin.ik(model, T)
        if all(len(s) for s in solutions):
            return T, np.array([s[rng.integers(len(s))] for s in solutions])


def random_sensing(counts, rng):
    """A (3, 3) bool array with counts[k] sensed joints on branch order[k], the branches and
    joints permuted at random."""
    sensed = np.zeros((3, 3), dtype=bool)
    for branch, n in zip(rng.permutation(3), counts):
        sensed[branch, rng.choice(3, size=n, replace=False)] = True
    return sensed


def pose_distance(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max()
