# SPDX-License-Identifier: BSD-3-Clause
"""parakin.plot renders to PNG without error: a manipulator at a pose (three branches and the
3-4 form), every assembly mode of the test vector, a conditioning slice."""

import os

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from conftest import MODELS_DIR, TEST_Q  # noqa: E402

import parakin  # noqa: E402
import parakin.plot  # noqa: E402


def is_png(path):
    with open(path, "rb") as f:
        return f.read(8) == b"\x89PNG\r\n\x1a\n" and os.path.getsize(path) > 10000


def test_manipulator_three_and_four_branches(example, tmp_path):
    ax = parakin.plot.draw_manipulator(example, TEST_Q, sensed="111/110/001", title="test vector")
    ax.figure.savefig(tmp_path / "three.png")
    assert is_png(tmp_path / "three.png")
    four = parakin.FourBranchModel.from_file(os.path.join(MODELS_DIR, "four-branch-eight-modes.yaml"))
    q = np.array([[0, 0.7, -1.1], [0, 0.7, -1.1], [0, -0.4, 0.9], [0, 1.3, 0.2]])
    result = parakin.fdp_four(four, q, "011/011/011/011")
    fig = parakin.plot.draw_modes(four, result, sensed="011/011/011/011")
    fig.savefig(tmp_path / "four.png")
    assert is_png(tmp_path / "four.png") and len(fig.axes) == 8
    plt.close("all")


def test_modes_side_by_side(example, tmp_path):
    result = parakin.fdp(example, TEST_Q, "111/110/001")
    fig = parakin.plot.draw_modes(example, result, sensed="111/110/001")
    assert len(fig.axes) == 4
    fig.savefig(tmp_path / "modes.png")
    assert is_png(tmp_path / "modes.png")
    with pytest.raises(ValueError, match="no assembly mode"):
        parakin.plot.draw_modes(example, parakin.fdp(example, TEST_Q, "111/000/111"))
    with pytest.raises(ValueError, match="sensed: expected 3 groups"):
        parakin.plot.draw_manipulator(example, TEST_Q, sensed="11/1")
    plt.close("all")


def test_conditioning_slice(tmp_path):
    rsi = parakin.Model.builtin("rsi-nominal")
    ax, index = parakin.plot.conditioning_slice(rsi, "111/111/111", z=-2.666, n=25)
    ax.figure.savefig(tmp_path / "slice.png")
    assert is_png(tmp_path / "slice.png")
    assert index.shape == (25, 25) and np.nanmax(index) <= 1 and np.isfinite(index).sum() > 100
    plt.close("all")
