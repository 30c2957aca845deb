#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""CLI tests of the `parakin` tool (python3 standard library only).

usage: test_cli.py PARAKIN MODELS_DIR [TEST ...]   (no TEST: run all; --list: names)
"""

import json
import math
import random
import os
import re
import select
import subprocess
import sys
import tempfile

# hand-controller.md section 1: the test vector of thesis Tables 2.6/2.7 (exact joint angles).
Q = [[1.473550925, -2.203317106, 1.813900369],
     [1.365411446, -2.159415481, 1.601548489],
     [1.512361271, -2.431260684, 1.638358332]]
POSE = [-0.3, 0.1, 0.2, 0.5, -0.1, 0.3]  # rpy (phi_z, theta_y, psi_x), position
# Table 2.7, 3-3-1 with joints 1 and 3 of branch 1 unsensed (1&3-0-0): four modes.
MODES_1AND3 = [[-0.300, 0.100, 0.200, 0.500, -0.100, 0.300],
               [-0.300, 0.100, -0.314, 0.457, -0.109, -0.079],
               [-0.300, 0.100, 1.874, 0.271, -1.033, 0.864],
               [-0.300, 0.100, -2.008, 0.110, -1.081, -0.524]]

PARAKIN = MODELS = None


def run(args, stdin=""):
    p = subprocess.run([PARAKIN] + args, input=stdin, capture_output=True, text=True, timeout=60)
    return p.returncode, p.stdout, p.stderr


def lines_in(requests):
    return "".join((r if isinstance(r, str) else json.dumps(r)) + "\n" for r in requests)


def fdp(requests, args=("--model", "example")):
    rc, out, err = run(["fdp"] + list(args), lines_in(requests))
    return rc, [json.loads(l) for l in out.splitlines()], err


def pose_of(sol):
    return sol["rpy"] + sol["position"]


def close(a, b, tol):
    return max(abs(x - y) for x, y in zip(a, b)) <= tol


def check(cond, msg):
    if not cond:
        raise AssertionError(msg)


def has_pose(result, pose, tol):
    return any(close(pose_of(s), pose, tol) for s in result["solutions"])


def check_solution(sol, branches=3):
    """Every field present and consistent: quaternion = rpy, joints finite, unit quaternion."""
    for key in ("rpy", "position", "quaternion", "points", "joints", "residual", "approximate"):
        check(key in sol, f"solution lacks {key}: {sol}")
    phi, theta, psi = sol["rpy"]
    cz, sz, cy, sy, cx, sx = (math.cos(phi / 2), math.sin(phi / 2), math.cos(theta / 2),
                              math.sin(theta / 2), math.cos(psi / 2), math.sin(psi / 2))
    q = [cz * cy * cx + sz * sy * sx, cz * cy * sx - sz * sy * cx,
         cz * sy * cx + sz * cy * sx, sz * cy * cx - cz * sy * sx]  # Rz Ry Rx
    if q[0] < 0:
        q = [-x for x in q]
    check(close(q, sol["quaternion"], 1e-9), f"quaternion {sol['quaternion']} is not rpy {sol['rpy']}")
    check(len(sol["points"]) == branches and all(len(p) == 3 for p in sol["points"]), "points shape")
    check(len(sol["joints"]) == branches and all(len(j) == 3 for j in sol["joints"]), "joints shape")


# --- tests ------------------------------------------------------------------------------

def test_fdp_333():
    """3-3-3 through the example model: the true pose (Table 2.7)."""
    rc, out, err = fdp([{"joints": Q}])
    check(rc == 0, f"exit {rc}: {err}")
    check(len(out) == 1 and out[0]["case"] == "3-3-3", out)
    check(out[0]["degenerate"] is False, out)
    check(has_pose(out[0], POSE, 1e-6), f"true pose not among {[pose_of(s) for s in out[0]['solutions']]}")
    for s in out[0]["solutions"]:
        check_solution(s)
        check(close(sum(s["joints"], []), sum(Q, []), 1e-12), "sensed joints not echoed")


def test_fdp_331():
    """sensed [[1,1,1],[1,1,1],[0,0,1]]: 3-3-1, true pose among the modes; unsensed values ignored."""
    sensed = [[1, 1, 1], [1, 1, 1], [0, 0, 1]]
    q = [Q[0], Q[1], [None, None, Q[2][2]]]
    rc, out, err = fdp([{"joints": q, "sensed": sensed},
                        {"joints": [Q[0], Q[1], [123.0, -4.0, Q[2][2]]], "sensed": sensed}])
    check(rc == 0, f"exit {rc}: {err}")
    check(out[0]["case"] == "3-3-1", out[0])
    check(has_pose(out[0], POSE, 1e-6), f"true pose not among {[pose_of(s) for s in out[0]['solutions']]}")
    for s in out[0]["solutions"]:
        check_solution(s)
    check(out[0] == out[1], "values of unsensed joints changed the answer")
    # Joints 1 and 2 are parallel: two (q1, q2) reach the same point, so compare the point.
    true = [s for s in out[0]["solutions"] if close(pose_of(s), POSE, 1e-6)][0]
    check(close(true["points"][2], [1.503385480, -1.179798196, 0.022054979], 1e-6), true["points"])


def test_fdp_331_table27():
    """Table 2.7, 1&3-0-0 (circle-torus): exactly the four listed modes, to three decimals."""
    rc, out, err = fdp([{"joints": [[None, Q[0][1], None], Q[1], Q[2]],
                         "sensed": [[False, True, False], [True] * 3, [True] * 3]}])
    check(rc == 0, f"exit {rc}: {err}")
    got = sorted(pose_of(s) for s in out[0]["solutions"])
    check(len(got) == 4, f"{len(got)} modes: {got}")
    for mode in MODES_1AND3:
        check(any(close(g, mode, 6e-4) for g in got), f"mode {mode} not among {got}")


def test_fdp_model_file_equals_builtin():
    """--model-file models/example.yaml answers exactly like --model example."""
    reqs = [{"joints": Q}, {"joints": [Q[0], Q[1], [None, None, Q[2][2]]],
                            "sensed": [[1, 1, 1], [1, 1, 1], [0, 0, 1]]}]
    a = run(["fdp", "--model", "example"], lines_in(reqs))
    b = run(["fdp", "--model-file", os.path.join(MODELS, "example.yaml")], lines_in(reqs))
    check(a == b and a[0] == 0, f"{a} != {b}")


def test_fdp_bad_lines():
    """Bad lines get {"error": "line N: ..."}; good lines still answered; exit 2."""
    requests = [
        {"joints": Q},                                                   # 1 good
        "this is not json",                                              # 2
        {"joints": [Q[0], Q[1]]},                                        # 3 wrong shape
        {"joints": [Q[0], [1, "x", 2], Q[2]]},                           # 4 not a number
        "",                                                              # 5 blank: skipped
        {"joints": [Q[0], Q[1], [None, 1, 2]]},                          # 6 sensed but null
        {"joints": Q, "sensed": [[1, 1, 1], [1, 0, 0], [0, 0, 1]]},      # 7 five sensors
        {"joints": Q, "sensed": [[1, 1, 1], [1, 1, 1], [0, 0, 0]]},      # 8 branch with none
        '{"joints": [[NaN, 1, 2], [1, 2, 3], [1, 2, 3]]}',               # 9 NaN is not JSON
        {"joints": Q, "sensed": [[1, 1, 2], [1, 1, 1], [1, 1, 1]]},      # 10 bad sensed value
        {"joints": Q, "snesed": 1},                                      # 11 unknown key
        {"joints": Q, "id": "last"},                                     # 12 good, id echoed
    ]
    rc, out, err = fdp(requests)
    check(rc == 2, f"exit {rc}, expected 2")
    check(err == "", f"stderr: {err!r}")
    check(len(out) == 11, f"{len(out)} output lines for 11 non-blank input lines")
    check("solutions" in out[0] and has_pose(out[0], POSE, 1e-6), out[0])
    expected = {2: "not JSON", 3: "joints: expected 3 elements", 4: "joints[1][1]: not a number",
                6: "joints[2][0]: null, but the joint is sensed", 7: "only 5 joints sensed",
                8: "has no sensed joint", 9: "not JSON", 10: "sensed[0][2]", 11: 'unknown key "snesed"'}
    numbers = [1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 12]
    for line, result in zip(numbers, out):
        if line in expected:
            check(list(result) == ["error"], f"line {line}: {result}")
            check(result["error"].startswith(f"line {line}: "), result)
            check(expected[line] in result["error"], f"line {line}: {result['error']!r} lacks {expected[line]!r}")
    check(out[-1]["id"] == "last" and has_pose(out[-1], POSE, 1e-6), out[-1])


def test_fdp_222():
    """2-2-2 (thesis 2.2.6): the true pose is among the modes; exit 0."""
    rc, out, err = fdp([{"joints": Q, "sensed": [[1, 1, 0], [0, 1, 1], [1, 0, 1]]}, {"joints": Q}])
    check(rc == 0, f"exit {rc}, expected 0: {err}")
    check(out[0]["case"] == "2-2-2" and has_pose(out[0], POSE, 1e-6), out[0])
    check(has_pose(out[1], POSE, 1e-6), out[1])


# models/four-branch-eight-modes.yaml (test/support/four_branch_designs.hpp, revolute_eight_design):
# the constructed 3-4 design with eight 2-2-2-2 modes. Its truth: joint 1 of each branch
# unsensed, joints 2 and 3 below; branch ends p_01, p_2, p_3.
FOUR_SENSED_Q = [[None, 0.7, -1.1], [None, 0.7, -1.1], [None, -0.4, 0.9], [None, 1.3, 0.2]]
_d2 = [1 / math.sqrt(1.16), 0, 0.4 / math.sqrt(1.16)]
FOUR_TRUTH = [[0.4, 0.9, 0.2], [0.4, 0.9, 0.2], [0.4 + 2 * _d2[0], 0, 0.2 + 2 * _d2[2]],
              [0.4 + 1.6 * _d2[2], 0, 0.2 - 1.6 * _d2[0]]]  # p_3 = f + 1.6 (y x d_2)


def four_model():
    return ("--model-file", os.path.join(MODELS, "four-branch-eight-modes.yaml"))


def has_points(result, points, tol):
    return any(all(close(a, b, tol) for a, b in zip(s["points"], points)) for s in result["solutions"])


def test_fdp_four_branch_2222():
    """A four-branch model file, 2-2-2-2 sensing: the eight modes of the constructed design."""
    rc, out, err = fdp([{"joints": FOUR_SENSED_Q, "sensed": [[0, 1, 1]] * 4}], four_model())
    check(rc == 0, f"exit {rc}: {err}")
    r = out[0]
    check(r["case"] == "2-2-2-2" and r["method"] == "concurrent" and r["status"] == "ok", r)
    check(len(r["solutions"]) == 8 and r["degenerate"] is False, f"{len(r['solutions'])} modes")
    check(has_points(r, FOUR_TRUTH, 1e-9), "the true assembly is not among the modes")
    for s in r["solutions"]:
        check_solution(s, 4)
        check(close(s["points"][0], s["points"][1], 1e-9), "concurrent ends apart")
        check(all(close(q[1:], g[1:], 1e-12) for q, g in zip(s["joints"], FOUR_SENSED_Q)), "sensed joints changed")


def test_fdp_four_branch_3311():
    """3-3-1-1 sensing of each 2-2-2-2 mode (its solved joints read back): that mode is among the answers."""
    rc, out, err = fdp([{"joints": FOUR_SENSED_Q, "sensed": [[0, 1, 1]] * 4}], four_model())
    modes = out[0]["solutions"]
    sensed = [[0, 0, 1], [0, 0, 1], [1, 1, 1], [1, 1, 1]]
    rc, res, err = fdp([{"joints": m["joints"], "sensed": sensed} for m in modes], four_model())
    check(rc == 0 and len(res) == 8, f"exit {rc}: {err}")
    for m, r in zip(modes, res):
        check(r["case"] == "1-1-3-3" and r["method"] == "two views", r)
        check(has_points(r, m["points"], 1e-6), f"mode {m['points']} not among {[s['points'] for s in r['solutions']]}")


def test_fdp_four_branch_bad_lines():
    """Four-branch sensing of the wrong length, bad sensings: one error line each, exit 2."""
    requests = [
        {"joints": FOUR_SENSED_Q, "sensed": [[0, 1, 1]] * 3},                  # 1 three rows
        {"joints": FOUR_SENSED_Q[:3], "sensed": [[0, 1, 1]] * 4},              # 2 three rows of joints
        {"joints": FOUR_SENSED_Q, "sensed": [[0, 1, 1]] * 2 + [[0, 0, 1]] * 2},  # 3 2-2-1-1: no closed form
        {"joints": FOUR_SENSED_Q, "sensed": [[0, 1, 1]] * 3 + [[0, 0, 0]]},    # 4 branch with none
        {"joints": Q, "sensed": [[1, 1, 1]] * 3},                              # 5 a three-branch line
        {"joints": FOUR_SENSED_Q, "sensed": [[0, 1, 1]] * 4, "id": 7},         # 6 good
    ]
    rc, out, err = fdp(requests, four_model())
    check(rc == 2 and err == "" and len(out) == 6, f"exit {rc}, {len(out)} lines, stderr {err!r}")
    expected = {1: "sensed: expected 4 elements, got 3", 2: "joints: expected 4 elements, got 3",
                3: "sensing 2-2-1-1 has no closed form for the 3-4 form",
                4: "branch C (sensed[3]) has no sensed joint", 5: "expected 4 elements, got 3"}
    for line, message in expected.items():
        r = out[line - 1]
        check(list(r) == ["error"] and r["error"].startswith(f"line {line}: ") and message in r["error"],
              f"line {line}: {r} lacks {message!r}")
    check(out[5]["id"] == 7 and len(out[5]["solutions"]) == 8, out[5])


def test_four_branch_model_file_errors():
    """A four-branch file whose concurrent branches do not meet, or one given to a three-branch command."""
    path = four_model()[1]
    rc, out, err = run(["model", "--model-file", path])
    with open(path) as f:
        text = f.read()
    check(rc == 0 and out == text, "re-formatting the four-branch model file changed it")
    with tempfile.TemporaryDirectory() as d:
        bad = os.path.join(d, "apart.yaml")
        lines = text.splitlines(keepends=True)
        k = [i for i, l in enumerate(lines) if "attachment_P:" in l][1]  # branches[1]
        lines[k] = lines[k].replace("attachment_P: [0,", "attachment_P: [0.001,")
        with open(bad, "w") as f:
            f.write("".join(lines))
        one_line_error(["fdp", "--model-file", bad], stdin=lines_in([{"joints": FOUR_SENSED_Q}]),
                       expect=f"{bad}:{k + 1}: branches[1].attachment_P: not equal to branches[0].attachment_P")
    one_line_error(["ik", "--model-file", path], expect="a four-branch 3-4 model; ik takes a three-branch model")


def test_fdp_flushes_each_line():
    """An answer arrives before stdin is closed."""
    p = subprocess.Popen([PARAKIN, "fdp", "--model", "example"], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    try:
        for _ in range(2):
            p.stdin.write(json.dumps({"joints": Q}) + "\n")
            p.stdin.flush()
            ready, _, _ = select.select([p.stdout], [], [], 30)
            check(ready, "no answer within 30 s while stdin is open")
            check(has_pose(json.loads(p.stdout.readline()), POSE, 1e-6), "wrong answer")
    finally:
        p.stdin.close()
        p.wait(timeout=30)
    check(p.returncode == 0, f"exit {p.returncode}")


def test_ik():
    """ik of the test pose lists the test vector among each branch's solutions; fdp of them."""
    rc, out, err = run(["ik", "--model", "example"],
                       lines_in([{"rpy": POSE[:3], "position": POSE[3:]}, {"rpy": [0, 0], "position": [0, 0, 0]},
                                 {"rpy": [0, 0, 0], "position": [0, 0, 100]}]))
    out = [json.loads(l) for l in out.splitlines()]
    check(rc == 2 and len(out) == 3, f"exit {rc}, {len(out)} lines: {err}")
    branches = out[0]["branches"]
    check([b["name"] for b in branches] == ["1", "2", "3"], branches)
    expected_points = [[0.962866200, 1.295648095, 0.596515217], [-0.966251680, -0.415849899, 0.281429804],
                       [1.503385480, -1.179798196, 0.022054979]]
    for b, q, p in zip(branches, Q, expected_points):
        check(close(b["point"], p, 1e-8), f"branch {b['name']} point {b['point']}")
        check(any(close(s, q, 1e-7) for s in b["solutions"]), f"branch {b['name']}: {q} not in {b['solutions']}")
        check(len(b["solutions"]) == 4, f"branch {b['name']}: {len(b['solutions'])} solutions (example: 4)")
    check(out[1]["error"].startswith("line 2: rpy"), out[1])
    check(all(b["solutions"] == [] for b in out[2]["branches"]), "unreachable pose has solutions")
    # Round trip: every combination of first solutions assembles back to the pose.
    rc, res, err = fdp([{"joints": [b["solutions"][k] for b in branches]} for k in range(4)])
    check(rc == 0, err)
    for r in res:
        check(has_pose(r, POSE, 1e-9), f"ik -> fdp lost the pose: {r}")


def test_ik_rsi_rest_pose():
    """rsi-nominal: the rest pose (0, 0, -2.666) has one solution per branch within the limits."""
    rc, out, err = run(["ik", "--model", "rsi-nominal"], lines_in([{"rpy": [0, 0, 0], "position": [0, 0, -2.666]}]))
    check(rc == 0, err)
    branches = json.loads(out)["branches"]
    check([b["name"] for b in branches] == ["A", "B", "C"], branches)
    for b in branches:
        check(len(b["solutions"]) == 1, f"branch {b['name']}: {b['solutions']}")
        check(close(b["solutions"][0], [0.420, -1.971, 1.571], 1e-3), b)


def test_ik_near_the_edge_of_reach():
    """A branch point just outside its reach (or at the tangency that bounds it) is answered
    within the miss tolerance, with each solution's miss; exact, it is answered []."""
    def ik(z, *args):
        rc, out, err = run(["ik", "--model", "example", "--no-joint-limits", *args],
                           lines_in([{"rpy": POSE[:3], "position": POSE[3:5] + [z]}]))
        check(rc == 0, err)
        return json.loads(out)
    # Raise the platform until branch 1 loses its solutions: the edge of its reach, bisected.
    inside, outside = POSE[5], POSE[5] + 10
    check(ik(inside, "--miss-tolerance", "0")["branches"][0]["solutions"], "the test pose is out of reach")
    check(not ik(outside, "--miss-tolerance", "0")["branches"][0]["solutions"], "10 in up is still in reach")
    for _ in range(50):
        mid = 0.5 * (inside + outside)
        if ik(mid, "--miss-tolerance", "0")["branches"][0]["solutions"]:
            inside = mid
        else:
            outside = mid
    beyond = outside + 1e-4
    exact = ik(beyond, "--miss-tolerance", "0")
    check(exact["branches"][0]["solutions"] == [] and exact["miss_tolerance"] == 0, exact)
    noisy = ik(beyond, "--noise", "0.003")
    tol = noisy["miss_tolerance"]
    b = noisy["branches"][0]
    check(tol > 1e-4, f"--noise 0.003 gives a miss tolerance of {tol}")
    check(b["solutions"] and len(b["misses"]) == len(b["solutions"]), b)
    check(all(0 < m <= tol for m in b["misses"]), f"misses {b['misses']} against the tolerance {tol}")
    # At the edge itself the default tolerance answers what round-off would lose.
    edge = ik(inside)["branches"][0]
    check(edge["solutions"] and all(m <= ik(inside)["miss_tolerance"] for m in edge["misses"]), edge)


def test_model_command():
    """`parakin model` writes the shipped files; --out writes atomically; files load back."""
    for name in ("example", "rsi-nominal"):
        rc, out, err = run(["model", "--model", name])
        with open(os.path.join(MODELS, name + ".yaml")) as f:
            check(rc == 0 and out == f.read(), f"{name}: output differs from models/{name}.yaml ({err})")
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "m.yaml")
        rc, out, err = run(["model", "--model", "rsi-nominal", "--out", path])
        check(rc == 0 and out == "" and err == "", (rc, out, err))
        check(os.listdir(d) == ["m.yaml"], os.listdir(d))
        rc, out, err = run(["model", "--model-file", path])
        with open(path) as f:
            check(rc == 0 and out == f.read(), "re-formatting a model file changed it")


def one_line_error(args, stdin="", expect=None):
    rc, out, err = run(args, stdin)
    check(rc == 2, f"{args}: exit {rc}, expected 2")
    check(out == "", f"{args}: stdout {out!r}")
    check(err.count("\n") == 1 and err.startswith("parakin: "), f"{args}: stderr not one line: {err!r}")
    if expect:
        check(expect in err, f"{args}: {err!r} lacks {expect!r}")


# RSI nominal gains and offsets (hand-controller.md section 2), channel 18 + 3 * branch + joint.
RSI_GAIN = [-0.002835, -0.002854, 0.002866, -0.002862, -0.002897, 0.002916, -0.002900, -0.002877, 0.002834]
RSI_OFFSET = [6.107738, 3.941238, -4.312349, 6.137053, 3.938330, -4.426159, 6.264743, 3.899044, -4.257495]


def rest_counts_log(rows, bias_channel=None, bias=0.0, from_row=0):
    """A counts log of the RSI device held at its rest pose, 0.7-count seeded noise."""
    import random
    rc, out, _ = run(["ik", "--model", "rsi-nominal"], lines_in([{"rpy": [0, 0, 0], "position": [0, 0, -2.666]}]))
    check(rc == 0, "ik failed")
    q = [j for b in json.loads(out)["branches"] for j in b["solutions"][0]]
    rng = random.Random(7)
    text = "time_s," + ",".join("ch%d" % (18 + k) for k in range(9)) + "\n"
    for r in range(rows):
        counts = [(q[k] - RSI_OFFSET[k]) / RSI_GAIN[k] + rng.gauss(0, 0.7) for k in range(9)]
        if bias_channel is not None and r >= from_row:
            counts[bias_channel - 18] += bias
        text += "%.3f," % (r * 1e-3) + ",".join("%d" % round(c) for c in counts) + "\n"
    return text


def test_monitor_nominal_then_isolated():
    rc, out, err = run(["monitor", "--model", "rsi-nominal"], rest_counts_log(120, 21, 80.0, 60))
    check(rc == 0, "exit %d: %s" % (rc, err))
    lines = [json.loads(l) for l in out.splitlines()]
    check(len(lines) == 120, "one line per row")
    for s in lines[:60]:
        check(s["mode"] == "nominal" and s["status"] == "consistent" and not s["detected"], "nominal: %s" % s)
        check(close(s["position"], [0, 0, -2.666], 0.05) and close(s["rpy"], [0, 0, 0], 0.05), "rest pose: %s" % s)
        check(0 < s["position_sigma"] < 0.05, "sigma: %s" % s)
    for s in lines[60:]:
        check(s["mode"] == "degraded" and s["isolated"] == "ch21" and s["latched"] == ["ch21"], "isolated: %s" % s)
        check(s["position"] is not None and close(s["position"], [0, 0, -2.666], 0.1), "fault-tolerant pose: %s" % s)
    check(lines[60]["row"] == 60 and lines[60]["reason"] == "jump", "an 80-count step is an impossible jump")


def test_monitor_bad_log():
    rc, out, err = run(["monitor", "--model", "rsi-nominal"], "time_s,ch18,ch19\n0,2000,2000\n")
    check(rc == 2 and err.count("\n") == 1 and "ch20" in err, "missing column: %d %r" % (rc, err))
    log = rest_counts_log(3).replace("\n0.001,", "\n0.001,x", 1)
    rc, out, err = run(["monitor", "--model", "rsi-nominal"], log)
    check(rc == 2 and ":3:" in err and "ch18" in err, "bad field names line and column: %r" % err)
    rc, out, err = run(["monitor", "--model", "rsi-nominal", "--false-alarm", "2"], "")
    check(rc == 2, "false-alarm out of range")


def test_version():
    rc, out, err = run(["--version"], "")
    with open(os.path.join(os.path.dirname(__file__), "..", "..", "include", "parakin", "stream", "packet.hpp")) as f:
        stream = re.search(r"protocol_version = (\d+);", f.read()).group(1)
    check(rc == 0 and out.startswith("parakin ") and f"(model file version 1, stream protocol version {stream})" in out,
          "--version: %d %r %r" % (rc, out, err))


def test_bad_arguments():
    """Wrong flag, unknown model, unreadable or bad model file: one line on stderr, exit 2."""
    one_line_error(["fdp", "--model", "example", "--bogus"], expect="--bogus")
    one_line_error(["fdp", "--model", "example", "--miss-tolerance", "-1"], expect="--miss-tolerance")
    one_line_error([], expect="subcommand")
    one_line_error(["frobnicate"], expect="unknown subcommand \"frobnicate\"")
    one_line_error(["fdp"], expect="--model")
    one_line_error(["fdp", "--model", "example", "--model-file", "x.yaml"], expect="excludes")
    one_line_error(["fdp", "--model", "no-such-model"], stdin=lines_in([{"joints": Q}]), expect="no-such-model")
    one_line_error(["ik", "--model-file", "/nonexistent/model.yaml"], expect="/nonexistent/model.yaml: cannot open")
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "bad.yaml")
        with open(os.path.join(MODELS, "example.yaml")) as f:
            text = f.read()
        lines = text.splitlines(keepends=True)
        k = [i for i, l in enumerate(lines) if 'name: "2"' in l][0] + 5  # branches[1].joints[2]
        lines[k] = lines[k].replace("alpha:", "alhpa:")
        with open(path, "w") as f:
            f.write("".join(lines))
        one_line_error(["fdp", "--model-file", path], expect=f"{path}:{k + 1}: branches[1].joints[2].alhpa: unknown key")
        one_line_error(["model", "--model", "example", "--out", os.path.join(d, "no-dir", "m.yaml")],
                       expect="cannot write in")
    rc, out, err = run(["--help"])
    check(rc == 0 and "fdp" in out, "--help")


def test_screws_case_2b():
    """parakin screws: 3.3.2 Case 2b (platform turned pi/2, third joints actuated) has rank 5,
    one unconstrained twist about the platform normal; a general pose has rank 6."""
    rc, out, err = run(["screws", "--model", "example", "--actuated-joints", "101/101/101"],
                       lines_in([{"rpy": [math.pi / 2, 0, 0], "position": [0, 0, 1]},
                                 {"rpy": [-0.3, 0.1, 0.2], "position": [0.5, -0.1, 0.3], "id": 7}]))
    check(rc == 0, f"exit {rc}: {err}")
    a, b = [json.loads(l) for l in out.splitlines()]
    check(a["rank"] == 5 and a["cases"] == ["2b"] and a["index"] < 1e-9, f"case 2b: {a}")
    check(a["thesis_cases"] == ["2b"] and b["thesis_cases"] == [], "six lines: both namings agree")
    check(len(a["twists"]) == 1 and abs(abs(a["twists"][0]["axis"][2]) - 1) < 1e-9, f"twist: {a['twists']}")
    check(b["id"] == 7 and b["rank"] == 6 and b["cases"] == [] and b["twists"] == [] and b["index"] > 0.1, f"general: {b}")
    check(len(b["singular_values"]) == 6 and b["singular_values"] == sorted(b["singular_values"], reverse=True), "sv")


def test_screws_cases_3b_and_5a():
    """parakin screws: the 2-2-2 witnesses of docs/screw-theory.md (Erratum): the example
    reaches Case 3b and Case 5a, against thesis 3.3.2 (joints 1 and 2 actuated)."""
    witnesses = [
        ("3b", [[-0.69094859466303293, -2.9382804515178527, -1.580862946154473],
                [0.74093680458966005, 1.2734062625638125, -1.3577536691149059],
                [-0.19466332987573856, 2.6821001832396005, -2.1543335345128489]], 0.346, -0.0159),
        ("5a", [[-0.10230100240745935, -1.6178695559825078, -0.88690685581639483],
                [1.6181810559198067, 2.193493870595943, -2.1091796698715508],
                [0.21643627193455953, -2.2906597899636183, -1.5445289725934948]], 0.870, 0.357)]
    rc, out, err = run(["screws", "--model", "example", "--actuated-joints", "110/110/110"],
                       lines_in([{"joints": q} for _, q, _, _ in witnesses]))
    check(rc == 0, f"exit {rc}: {err}")
    for (name, _, sigma5, pitch), line in zip(witnesses, out.splitlines()):
        r = json.loads(line)
        sv = r["singular_values"]
        check(r["rank"] == 5 and r["cases"] == [name], f"{name}: {r}")
        check(sv[5] < 1e-9 and abs(sv[4] - sigma5) < 1e-3, f"{name} singular values: {sv}")
        check(len(r["twists"]) == 1 and abs(r["twists"][0]["pitch"] - pitch) < 1e-3, f"{name} twist: {r['twists']}")


def test_screws_bad_arguments():
    """parakin screws: layouts that are not three-branch actuations are refused (exit 2)."""
    one_line_error(["screws", "--model", "example"], expect="--actuated")
    one_line_error(["screws", "--model", "example", "--actuated", "3-3-0"], expect="3-3-0")
    one_line_error(["screws", "--model", "example", "--actuated", "2-2-1"], expect="fewer than six")
    one_line_error(["screws", "--model", "example", "--actuated-joints", "111/11/011"], expect="111/11/011")
    one_line_error(["screws", "--model", "example", "--actuated", "3-3-2", "--actuated-joints", "111/110/011"],
                   expect="disagrees")
    rc, out, err = run(["screws", "--model", "example", "--actuated", "3-3-2"],
                       lines_in([{"rpy": [0, 0, 0], "position": [0, 0, 40]}, {"rpy": [0, 0]}]))
    check(rc == 2, f"exit {rc}")
    far, bad = [json.loads(l) for l in out.splitlines()]
    check("cannot reach" in far["error"] and bad["error"].startswith("line 2: rpy"), f"{far} {bad}")

    one_line_error(["survey", "--model", "example", "--form", "4-4"], expect="--form")


# --- bad input of every class (docs/limits.md) ------------------------------------------

GOOD = json.dumps({"joints": Q}) + "\n"


def run_bytes(args, stdin="", stdout=subprocess.PIPE):
    p = subprocess.run([PARAKIN] + args, input=stdin.encode() if isinstance(stdin, str) else stdin,
                       stdout=stdout, stderr=subprocess.PIPE, timeout=60)
    return p.returncode, (p.stdout or b"").decode(errors="replace"), p.stderr.decode(errors="replace")


def one_line_error_with(args, expect, stdin=""):
    rc, out, err = run_bytes(args, stdin)
    check(rc == 2, f"{args}: exit {rc}, expected 2 ({err!r})")
    check(err.count("\n") == 1 and err.startswith("parakin: "), f"{args}: stderr not one line: {err!r}")
    check(expect in err, f"{args}: {err!r} lacks {expect!r}")
    return err


# --- numbers ---------------------------------------------------------------------------

def test_numbers_refuse_nan_infinity_empty_hex_garbage():
    for value in ("nan", "NaN", "inf", "-inf", "", "0x10", "1e5x", " 1", "1,5", "1e999"):
        one_line_error_with(["fdp", "--model", "example", "--miss-tolerance", value], "--miss-tolerance: not a number")
        one_line_error_with(["monitor", "--model", "rsi-nominal", "--false-alarm", value], "--false-alarm: not a number")
        one_line_error_with(["monitor", "--model", "rsi-nominal", "--rate", value], "--rate: not a number")
    for value in ("1.5", "", "0x3", "2e0", "-1"):
        one_line_error_with(["survey", "--model", "rsi-nominal", "--starts", value], "--starts: ")


def test_ranges_read_readably():
    err = one_line_error_with(["fdp", "--model", "example", "--miss-tolerance", "-1"], "--miss-tolerance: -1 not >= 0")
    check(len(err) < 200, f"range message too long: {err!r}")
    one_line_error_with(["monitor", "--model", "rsi-nominal", "--false-alarm", "0.9"], "0.9 not in [1e-15, 0.1]")


def test_unknown_subcommand_says_unknown():
    one_line_error_with(["frobnicate"], 'unknown subcommand "frobnicate"')


# --- JSON lines ------------------------------------------------------------------------

def answers(stdin, args=("fdp", "--model", "example")):
    rc, out, err = run_bytes(list(args), stdin)
    return rc, [json.loads(l) for l in out.splitlines()], err


def test_deep_nesting_is_one_error_line_and_the_rest_go_on():
    for deep in ('{"id": ' + "[" * 100000 + "]" * 100000 + ', "joints": 1}', "{" * 500000,
                 '{"joints": ' + "[" * 65 + "]" * 65 + "}"):
        for args in (("fdp", "--model", "example"), ("ik", "--model", "example"),
                     ("screws", "--model", "rsi-nominal", "--actuated", "3-3-3")):
            rc, lines, err = answers(deep + "\n" + GOOD, args)
            check(rc == 2 and len(lines) == 2, f"{args}: exit {rc}, {len(lines)} lines, {err[:200]!r}")
            check("nested deeper than 64" in lines[0]["error"], lines[0])
            check("error" not in lines[1] or args[0] != "fdp", lines[1])
    rc, lines, err = answers('{"joints": ' + "[" * 60 + "]" * 60 + "}\n")
    check("nested" not in lines[0]["error"], "60 levels are within the limit")


def test_long_line_is_one_error_line_and_the_rest_go_on():
    rc, lines, err = answers('{"joints": [' + "0," * 600000 + "0]}\n" + GOOD)
    check(rc == 2 and len(lines) == 2, (rc, len(lines), err))
    check("longer than 1048576 bytes" in lines[0]["error"], lines[0])
    check("solutions" in lines[1], lines[1])


def test_binary_input_ends_with_one_error_line():
    with open("/dev/zero", "rb") as zero:
        p = subprocess.run([PARAKIN, "fdp", "--model", "example"], stdin=zero, capture_output=True, timeout=20)
    out = p.stdout.decode().splitlines()
    check(p.returncode == 2 and len(out) == 1 and "NUL byte" in json.loads(out[0])["error"], (p.returncode, out))


def test_monitor_of_endless_input_is_one_error():
    for source in ("/dev/zero", "/dev/urandom"):
        with open(source, "rb") as f:
            p = subprocess.run([PARAKIN, "monitor", "--model", "rsi-nominal"], stdin=f, capture_output=True, timeout=20)
        err = p.stderr.decode(errors="replace")
        check(p.returncode == 2 and err.count("\n") == 1 and "<stdin>:1: " in err, (source, p.returncode, err[:200]))


def test_unwritable_stdout_is_an_error():
    for args, stdin in ((["fdp", "--model", "example"], GOOD),
                        (["ik", "--model", "example"], '{"rpy": [0, 0, 0], "position": [0, 0, 2]}\n'),
                        (["model", "--model", "example"], "")):
        with open("/dev/full", "w") as full:
            rc, _, err = run_bytes(args, stdin, stdout=full)
        check(rc == 2 and "cannot write to stdout: No space left on device" in err, f"{args}: {rc} {err!r}")
        rc, _, err = run_bytes(args, stdin, stdout=subprocess.DEVNULL)
        check(rc == 0, f"{args}: {rc} {err!r}")
    p = subprocess.run(["sh", "-c", f"'{PARAKIN}' fdp --model example >&-"], input=GOOD.encode(),
                       capture_output=True, timeout=20)
    check(p.returncode == 2 and b"cannot write to stdout" in p.stderr, (p.returncode, p.stderr))


# --- files -----------------------------------------------------------------------------

def test_special_files_are_refused():
    with tempfile.TemporaryDirectory() as d:
        fifo = os.path.join(d, "fifo")
        os.mkfifo(fifo)
        for path, kind in (("/dev/zero", "a character device"), ("/dev/urandom", "a character device"),
                           (d, "a directory"), (fifo, "a FIFO")):
            one_line_error_with(["fdp", "--model-file", path], f"{path}: not a regular file ({kind})")


def test_model_out_refuses_special_files_and_writes_through_symlinks():
    one_line_error_with(["model", "--model", "example", "--out", "/dev/full"], "not a regular file (a character device)")
    check(os.path.exists("/dev/full") and not os.path.isfile("/dev/full"), "/dev/full replaced")
    with tempfile.TemporaryDirectory() as d:
        target, link = os.path.join(d, "target.yaml"), os.path.join(d, "link.yaml")
        with open(target, "w") as f:
            f.write("old\n")
        os.symlink("target.yaml", link)
        rc, out, err = run_bytes(["model", "--model", "example", "--out", link])
        check(rc == 0, err)
        check(os.path.islink(link) and os.readlink(link) == "target.yaml", "the link was replaced")
        with open(target) as f, open(os.path.join(MODELS, "example.yaml")) as g:
            check(f.read() == g.read(), "the target was not written")
        check(sorted(os.listdir(d)) == ["link.yaml", "target.yaml"], os.listdir(d))


# --- values and names ------------------------------------------------------------------

def test_shipped_models_by_name():
    rc, out, err = run_bytes(["model", "--model", "rsi-thesis-complete"])
    check(rc == 0 and 'name: "rsi-thesis-complete"' in out, (rc, out[:200], err))
    one_line_error_with(["fdp", "--model", "nope"], "unknown model (models: example, rsi-nominal, rsi-thesis-original")


def noisy(q, sigma, rng):
    return [[x + rng.gauss(0, sigma) for x in b] for b in q]


def test_fdp_333_noisy_answers_the_closest_pose():
    """All nine joints sensed with 0.003 rad of noise (20 seeds): by default the closest pose
    with its residual; with --noise 0.003 within the derived tolerance, status ok."""
    for seed in range(20):
        q = noisy(Q, 0.003, random.Random(seed))
        for args, status in ((("--model", "example"), ("ok", "outside tolerance")),
                             (("--model", "example", "--noise", "0.003"), ("ok",))):
            rc, out, err = fdp([{"joints": q}], args)
            check(rc == 0 and len(out) == 1, f"seed {seed} {args}: exit {rc}: {err}")
            a = out[0]
            check(a["status"] in status and len(a["solutions"]) == 1, f"seed {seed} {args}: {a}")
            s = a["solutions"][0]
            check_solution(s)
            check(0 < s["residual"] < 0.1 and has_pose(a, POSE, 0.1), f"seed {seed}: closest pose {pose_of(s)}")
            if a["status"] != "ok":
                check(a["smallest_miss"] == s["residual"] > a["miss_tolerance"], f"seed {seed}: miss {a}")


def test_fdp_no_solution_reports_the_smallest_miss():
    """3-3-2 from noisy readings: the default tolerance (exact readings) misses and says by
    how much and with which tolerance; the noise's tolerance answers."""
    sensed = [[1, 1, 1], [1, 1, 1], [1, 1, 0]]
    for seed in range(10):
        q = noisy(Q, 0.003, random.Random(seed))
        q[2][2] = None
        rc, out, err = fdp([{"joints": q, "sensed": sensed}])
        check(rc == 0, f"seed {seed}: exit {rc}: {err}")
        a = out[0]
        if a["status"] == "no solution":
            check(a["solutions"] == [] and a["smallest_miss"] > a["miss_tolerance"] > 0, f"seed {seed}: {a}")
            check(a["closest"]["residual"] == a["smallest_miss"], f"seed {seed}: closest {a}")
        rc, out, err = fdp([{"joints": q, "sensed": sensed}], ("--model", "example", "--noise", "0.003"))
        check(rc == 0 and out[0]["status"] == "ok" and "smallest_miss" not in out[0], f"seed {seed}: {out}")
        check(has_pose(out[0], POSE, 0.1), f"seed {seed}: pose not found: {out}")


def test_fdp_noise_counts_through_the_gains():
    """--noise-counts: the tolerance grows with the noise as hcd's does (quantisation
    included); the default for a model with sensors is hcd's 0.7 counts; a model without
    sensors refuses it in one line."""
    line = [{"joints": Q}]
    tol = {}
    for args in ((), ("--noise-counts", "0.7"), ("--noise-counts", "1.4")):
        rc, out, err = fdp(line, ("--model", "rsi-nominal") + args)
        check(rc == 0, f"{args}: exit {rc}: {err}")
        tol[args[1] if args else "default"] = out[0]["miss_tolerance"]
    check(tol["default"] == tol["0.7"], f"default is hcd's 0.7 counts: {tol}")
    expect = math.sqrt((1.4 ** 2 + 1 / 12) / (0.7 ** 2 + 1 / 12))
    check(abs(tol["1.4"] / tol["0.7"] - expect) < 1e-9, f"tolerance ratio {tol}")
    one_line_error(["fdp", "--model", "example", "--noise-counts", "0.7"], lines_in(line), expect="no sensors")
    one_line_error(["fdp", "--model", "example", "--noise", "0.1", "--miss-tolerance", "0.1"], expect="--noise")


def test_screws_explains_the_case_and_the_index():
    """screws says what a case means and where the index stands against hcd's 0.05 / 0.08."""
    rc, out, err = run(["screws", "--model", "example", "--actuated-joints", "101/101/101"],
                       lines_in([{"rpy": [math.pi / 2, 0, 0], "position": [0, 0, 1]},
                                 {"rpy": [-0.3, 0.1, 0.2], "position": [0.5, -0.1, 0.3]}]))
    check(rc == 0, f"exit {rc}: {err}")
    a, b = [json.loads(l) for l in out.splitlines()]
    check(len(a["meaning"]) == 1 and "Case 2b" in a["meaning"][0] and "flat pencil" in a["meaning"][0], a["meaning"])
    check("below hcd's near_uncertainty 0.05" in a["index_against_hcd"], a["index_against_hcd"])
    check(b["meaning"] == [] and "not near an uncertainty" in b["index_against_hcd"], b["index_against_hcd"])


def test_survey_leaves_unsurveyed_columns_blank():
    rc, out, err = run(["survey", "--model", "example", "--quick"])
    check(rc == 0, f"exit {rc}: {err}")
    row = [l for l in out.splitlines() if l.startswith("min idx")][0]
    cells = [c.strip() for c in row.split("|")[1:]]
    check("" in cells and "1.0e+00" not in cells, f"unsurveyed columns: {row!r}")
    check(all(c == "" or float(c) <= 1 for c in cells), row)


def test_help_shows_defaults():
    """Every option of every subcommand that takes a value and is not required shows its
    default (=VALUE) or says it in words."""
    rc, out, _ = run(["--help"])
    subcommands = [l.split()[0] for l in out.split("Subcommands:")[1].splitlines() if l.strip()]
    check("calibrate" in subcommands or "fdp" in subcommands, subcommands)
    for sub in subcommands:
        rc, text, err = run([sub, "--help"])
        check(rc == 0, f"{sub} --help: {err}")
        options = []  # an option's lines, its description's continuation joined
        for line in text.splitlines():
            if line.strip().startswith("--") or not options:
                options.append(line)
            else:
                options[-1] += " " + line.strip()
        for line in options:
            words = line.split()
            if not words or not words[0].startswith("--") or words[0] == "--help" or len(words) < 2:
                continue
            if not words[1].split(":")[0].replace("-", "").replace("/", "").isupper() or "REQUIRED" in line or "Excludes:" in line and "--model" in words[0]:
                continue  # a flag, a required option, the model choice
            typ = words[1]
            shows = "=" in line.split("Excludes:")[0] or "default" in line.lower() or typ.split(":")[0] in ("TEXT", "FILE", "NAME", "N-N-N", "111/110/011")
            check(shows, f"{sub} {words[0]}: no default in --help: {line.strip()!r}")


TESTS = {name[5:]: f for name, f in sorted(globals().items()) if name.startswith("test_")}


def main(argv):
    global PARAKIN, MODELS
    if len(argv) >= 2 and argv[1] == "--list":
        print("\n".join(TESTS))
        return 0
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    PARAKIN, MODELS = argv[1], argv[2]
    names = argv[3:] or list(TESTS)
    failed = 0
    for name in names:
        try:
            TESTS[name]()
            print(f"ok   {name}")
        except Exception as e:  # noqa: BLE001 - report and go on
            failed += 1
            print(f"FAIL {name}: {type(e).__name__}: {e}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
