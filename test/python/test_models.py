# SPDX-License-Identifier: BSD-3-Clause
"""parakin.Model / FourBranchModel: built-in and file models, parameters by name, pickling
and copying, inverse displacement and branch forward kinematics, and the errors."""

import copy
import os
import pickle

import numpy as np
import pytest
from conftest import MODELS_DIR, TEST_POSE, random_configuration

import parakin


def test_builtin_and_named_models():
    assert parakin.Model.builtin("example").unit == "inch"
    assert parakin.model_names()[:2] == ["example", "rsi-nominal"]
    assert isinstance(parakin.load_model("rsi-four-branch"), parakin.FourBranchModel)
    rsi = parakin.load_model("rsi-nominal")
    assert rsi.branch_names == ["A", "B", "C"]
    assert rsi.sensor_channels.tolist() == [[18, 19, 20], [21, 22, 23], [24, 25, 26]]
    assert rsi.attachment_points.shape == (3, 3) and rsi.joint_limits.shape == (3, 3, 2)


def test_parameters_by_name(example):
    names = example.parameter_names()
    assert len(names) == 60 and names[0] == "g_1" and example["g_1"] == 3.2
    assert list(example.parameters()) == names
    q = np.zeros(3)
    before = parakin.branch_end(example, 0, q)
    example["g_1"] = 3.5  # joints[0].a: the first link grows, the branch end moves
    assert example["g_1"] == 3.5
    assert not np.allclose(parakin.branch_end(example, 0, q), before)
    with pytest.raises(KeyError, match="no parameter \"g_X\""):
        example["g_X"]
    with pytest.raises(ValueError, match="not a finite number"):
        example["g_1"] = float("nan")


def test_pickle_copy_and_yaml_round_trip(example):
    example["h_2"] = 4.123456789012345
    for clone in (pickle.loads(pickle.dumps(example)), copy.copy(example), copy.deepcopy(example),
                  parakin.Model.from_yaml(example.to_yaml()), parakin.Model(example)):
        assert clone == example and clone["h_2"] == 4.123456789012345
    clone = copy.deepcopy(example)
    clone["h_2"] = 1.0
    assert example["h_2"] == 4.123456789012345 and clone != example
    four = parakin.load_model("four-branch-eight-modes")
    assert pickle.loads(pickle.dumps(four)) == four


def test_save_and_load(example, tmp_path):
    path = str(tmp_path / "m.yaml")
    example.name = "saved"
    example.save(path)
    assert parakin.Model.from_file(path) == example
    assert parakin.load_model(path).name == "saved"


def test_model_file_errors_name_file_line_and_key(tmp_path):
    text = open(os.path.join(MODELS_DIR, "example.yaml")).read().replace("alpha_b: 1.5707963267948966",
                                                                         "alpha_b: 1.5x", 1)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(parakin.ModelFileError, match=r"bad\.yaml:\d+: branches\[0\]\.base\.alpha_b: "):
        parakin.Model.from_file(str(bad))
    with pytest.raises(parakin.ModelFileError, match="no-such-model: cannot open"):
        parakin.load_model("no-such-model")  # not a name: a path
    with pytest.raises(ValueError, match="no built-in model \"nope\""):
        parakin.Model.builtin("nope")
    with pytest.raises(ValueError):  # ModelFileError is a ValueError
        parakin.Model.from_yaml("version: 1\n")


def test_ik_and_branch_kinematics(example):
    rng = np.random.default_rng(3)
    for _ in range(20):
        T, q = random_configuration(example, rng)
        targets = (T[:3, :3] @ example.attachment_points.T).T + T[:3, 3]
        for i, solutions in enumerate(parakin.ik(example, T)):
            assert 1 <= len(solutions) <= 8
            for s in solutions:
                assert np.allclose(parakin.branch_end(example, i, s), targets[i], atol=1e-9)
        assert np.allclose(parakin.branch_ends(example, q), targets, atol=1e-9)
        frames = parakin.branch_frames(example, 0, q[0])
        assert frames.shape == (4, 4, 4) and np.allclose(frames[0], example.base_transforms[0])
    batch = np.stack([random_configuration(example, rng)[1] for _ in range(5)])
    assert np.allclose(parakin.branch_ends(example, batch), [parakin.branch_ends(example, x) for x in batch])
    assert np.allclose(parakin.pose(parakin.rpy(TEST_POSE), TEST_POSE[:3, 3]), TEST_POSE)


@pytest.mark.parametrize("call, message", [
    (lambda m: parakin.fdp(m, np.zeros((2, 3)), "111/111/111"), r"fdp: q: expected shape \(3, 3\), got \(2, 3\)"),
    (lambda m: parakin.fdp(m, np.zeros((3, 3)), "111/11/111"), "fdp: sensed: expected 3 groups of three 0/1"),
    (lambda m: parakin.fdp(m, np.zeros((3, 3)), np.full((3, 3), 2)), "fdp: sensed: entries must be 0/1"),
    (lambda m: parakin.fdp(m, "abc", "111/111/111"), "fdp: q: expected an array of numbers"),
    (lambda m: parakin.fdp(m, np.zeros((3, 3)), "111/111/111", miss_tolerance=-1), "miss_tolerance must be"),
    (lambda m: parakin.fdp_batch(m, np.zeros((4, 3)), "111/111/111"), r"fdp_batch: q: expected shape \(N, 3, 3\)"),
    (lambda m: parakin.fdp_batch(m, np.zeros((4, 3, 3)), np.ones((3, 3, 3))), r"expected shape \(4, 3, 3\)"),
    (lambda m: parakin.branch_end(m, 3, np.zeros(3)), "branch_end: branch must be 0..2, got 3"),
    (lambda m: parakin.ik(m, np.eye(4) * 2), "ik: pose: the upper-left 3x3 block is not a rotation"),
])
def test_bad_input_is_one_clear_value_error(example, call, message):
    with pytest.raises(ValueError, match=message):
        call(example)
