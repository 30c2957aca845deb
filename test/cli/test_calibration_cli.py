#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""CLI tests of `parakin simulate` and `parakin calibrate` (python3 standard library only).

usage: test_calibration_cli.py PARAKIN MODELS_DIR [TEST ...]   (no TEST: run all; --list: names)
"""

import csv
import json
import math
import os
import re
import subprocess
import sys
import tempfile

PARAKIN = MODELS = None
SUMMARY_KEYS = ["converged", "iterations", "cost", "parameters", "std_errors", "not_identifiable", "residuals"]


def run(args):
    p = subprocess.run([PARAKIN] + args, capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def check(cond, msg):
    if not cond:
        raise AssertionError(msg)


def simulate(tmp, name, extra, model="rsi-thesis-improved.yaml"):
    path = os.path.join(tmp, name)
    rc, out, err = run(["simulate", "--model-file", os.path.join(MODELS, model), "--out", path] + extra)
    check(rc == 0, f"simulate failed: {err}")
    return path


def calibrate(tmp, log, level, extra=()):
    out, summary = os.path.join(tmp, "cal.yaml"), os.path.join(tmp, "summary.json")
    rc, _, err = run(["calibrate", "--model", "rsi-nominal", "--level", level, "--log", log,
                      "--out", out, "--summary", summary] + list(extra))
    return rc, err, out, summary


def test_simulate_poses_log_format():
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "d.csv", ["--poses", "30", "--seed", "4", "--samples-per-pose", "20"])
        rows = list(csv.DictReader(open(log)))
        check(len(rows) == 30, f"{len(rows)} rows")
        check(all(f"ch{c}" in rows[0] for c in range(18, 27)), "channels")
        counts = [float(r["ch18"]) for r in rows]
        check(all(1024 < c < 3072 for c in counts), "counts in the pots' span")
        check(len(set(counts)) > 20, "poses differ")
        again = simulate(tmp, "e.csv", ["--poses", "30", "--seed", "4"])
        check(open(again).read() == open(log).read(), "same seed, same data")


def test_simulate_fixture_table52():
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "f.csv", ["--fixture"])
        rows = list(csv.DictReader(open(log)))
        check(40 <= len(rows) <= 48, f"{len(rows)} fixture poses")
        check(float(rows[0]["z"]) == -3.966 and float(rows[0]["thz"]) == 0, "Table 5.2 pose 1")


def test_calibrate_improved_summary():
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "d.csv", ["--poses", "100", "--seed", "5"])
        report = os.path.join(tmp, "r.html")
        rc, err, out, summary = calibrate(tmp, log, "improved", ["--report", report])
        check(rc == 0, f"calibrate rc {rc}: {err}")
        s = json.load(open(summary))
        check(list(s)[:len(SUMMARY_KEYS)] == SUMMARY_KEYS, f"keys {list(s)}")
        check(s["converged"] is True and s["iterations"] > 0, "converged")
        check(s["cost"]["final"] < s["cost"]["initial"], "cost went down")
        check(len(s["parameters"]) == 44 and set(s["parameters"]) == set(s["std_errors"]), "44 free")
        check(s["identifiability"]["rank"] == 36 and len(s["not_identifiable"]) == 8, "rank 36")
        for edge in ("AB", "BC", "AC"):
            before, after = s["residuals"]["before"][edge], s["residuals"]["after"][edge]
            check(set(after) == {"min", "max", "mean", "std"}, "stats")
            check(after["std"] < 0.5 * before["std"] and after["std"] < 0.005, f"{edge} std {after['std']}")
        # The calibrated model loads in the other tools.
        rc, outp, err = run(["model", "--model-file", out])
        check(rc == 0, f"model: {err}")
        html = open(report).read()
        check(html.startswith("<!DOCTYPE html>") and html.count("<svg") == 10 and "</html>" in html, "report")
        check("gain_A1" in html and "Not determined" in html, "report table")


def test_calibrate_fixture_objective():
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "f.csv", ["--fixture"], model="rsi-thesis-original.yaml")
        rc, err, _, summary = calibrate(tmp, log, "original", ["--fixture"])
        check(rc == 0, f"rc {rc}: {err}")
        s1 = json.load(open(summary))
        check(s1["converged"], "converged")
        # Joint-level regression first (5.3.1): the pots start nearer, the cost starts lower.
        rc, err, _, summary2 = calibrate(tmp, log, "original", ["--fixture", "--joint-level"])
        check(rc == 0, f"--joint-level rc {rc}: {err}")
        s2 = json.load(open(summary2))
        check(s2["converged"] and s2["cost"]["initial"] < s1["cost"]["initial"], "joint-level start")


def test_calibrate_free_fix_thesis_runs():
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "d.csv", ["--poses", "60", "--seed", "6"])
        for level, fix, free, n in (("original", "geometry", "", 18), ("complete", "zb_*", "", 56),
                                    ("original", "pots", "", 11), ("original", "", "zb_B", 30)):
            extra = (["--fix", fix] if fix else []) + (["--free", free] if free else [])
            rc, err, _, summary = calibrate(tmp, log, level, extra)
            check(rc == 0, f"{level} {fix} rc {rc}: {err}")
            check(len(json.load(open(summary))["parameters"]) == n, f"{level} --fix {fix}: {n} free")


def test_capture_workflow():
    with tempfile.TemporaryDirectory() as tmp:
        rec = simulate(tmp, "rec.csv", ["--poses", "60", "--hold", "30", "--move", "20", "--seed", "8"])
        check(len(open(rec).readlines()) == 1 + 60 * 50, "one row per sample")
        poses = os.path.join(tmp, "poses.csv")
        rc, out, err = run(["capture", "--model", "rsi-nominal", "--log", rec, "--out", poses, "--level", "original"])
        check(rc == 0, f"capture rc {rc}: {err} {out}")
        v = json.loads(out)
        check(v["still_poses"] == 60 and v["poses"] == 60 and v["good"] is True, f"verdict {v}")
        check(v["rank"] == 29 and set(v["coverage"]) == {f"{b}{j}" for b in "ABC" for j in "123"}, "rank, coverage")
        check(len(open(poses).readlines()) == 61, "poses written")
        rc, err, _, summary = calibrate(tmp, poses, "original")
        check(rc == 0 and json.load(open(summary))["converged"], f"calibrate the captured poses: {err}")
        rc, out, err = run(["capture", "--model", "rsi-nominal", "--log", rec, "--out", poses, "--max-poses", "10"])
        check(rc == 1 and json.loads(out)["good"] is False and json.loads(out)["advice"], "too few poses judged")


def bad(args, needle):
    rc, out, err = run(args)
    check(rc == 2, f"rc {rc} for {args}: {err}")
    check(err.count("\n") == 1 and needle in err, f"one line naming {needle!r}: {err!r}")


def test_calibrate_bad_input():
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "d.csv", ["--poses", "40", "--seed", "7"])
        out, summary = os.path.join(tmp, "o.yaml"), os.path.join(tmp, "o.json")
        base = ["calibrate", "--model", "rsi-nominal", "--level", "improved", "--out", out, "--summary", summary]
        empty = os.path.join(tmp, "empty.csv")
        open(empty, "w").write(",".join(f"ch{c}" for c in range(18, 27)) + "\n")
        bad(base + ["--log", empty], "no data rows")
        few = os.path.join(tmp, "few.csv")
        open(few, "w").write("".join(open(log).readlines()[:6]))
        bad(base + ["--log", few], "too few poses")
        lines = open(log).readlines()
        fields = lines[3].split(",")
        fields[2] = "nan"
        lines[3] = ",".join(fields)
        nan = os.path.join(tmp, "nan.csv")
        open(nan, "w").write("".join(lines))
        bad(base + ["--log", nan], "nan.csv:4")
        bad(base + ["--log", log, "--free", "h_Q"], "unknown parameter \"h_Q\"")
        bad(base + ["--log", log, "--fix", "zz_*"], "unknown parameter")
        bad(["calibrate", "--model", "rsi-nominal", "--level", "best", "--log", log, "--out", out,
             "--summary", summary], "--level")
        bad(base + ["--log", log, "--fixture"], "fixture")
        check(not os.path.exists(out) and not os.path.exists(summary), "nothing written on bad input")
        bad(["simulate", "--model", "rsi-nominal", "--out", os.path.join(tmp, "x.csv")], "--poses")
        for cell in ("1e308", "99999", "4096"):
            fields[2] = cell
            lines[3] = ",".join(fields)
            span = os.path.join(tmp, "span.csv")
            open(span, "w").write("".join(lines))
            bad(base + ["--log", span], "span.csv:4: ch19: counts beyond the converter's span 0..4095")
            bad(["capture", "--model", "rsi-nominal", "--log", span, "--out", os.path.join(tmp, "c.csv")],
                "span.csv:4: ch19: counts beyond")
        for edges in ("1e308,1,1", "1,1", "1,1,1,1", "nan,1,1", "0,1,1"):
            bad(base + ["--log", log, "--edges", edges], "--edges: expected three positive lengths")
        for command in (["simulate", "--poses", "5", "--out", os.path.join(tmp, "e.csv")],
                        ["calibrate", "--level", "original", "--log", log, "--out", out, "--summary", summary]):
            bad([command[0], "--model", "example"] + command[1:], "model example has no sensors wired")
        check(not os.path.exists(out) and not os.path.exists(summary), "nothing written on bad input")


def test_calibrate_checks_every_output_before_writing_any():
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "d.csv", ["--poses", "40", "--seed", "7"])
        out = os.path.join(tmp, "o.yaml")
        open(out, "w").write("an earlier model\n")
        base = ["calibrate", "--model", "rsi-nominal", "--level", "original", "--log", log, "--out", out]
        bad(base + ["--summary", "/nonexistent/dir/s.json"], "cannot write in /nonexistent/dir")
        bad(base + ["--summary", out], "the same file as the other output")
        link = os.path.join(tmp, "link.json")
        os.symlink("o.yaml", link)
        bad(base + ["--summary", link], "the same file as the other output")
        bad(base + ["--summary", os.path.join(tmp, "s.json"), "--report", "/dev/full"], "not a regular file")
        check(open(out).read() == "an earlier model\n", "--out replaced by a refused run")
        rc, _, err = run(base + ["--summary", os.path.join(tmp, "s.json")])
        check(rc in (0, 1) and "\n# parakin model file" in open(out).read(), err)


def capture(tmp, rec, name, extra=()):
    out = os.path.join(tmp, name)
    level = [] if "--level" in extra else ["--level", "original"]
    rc, stdout, err = run(["capture", "--model", "rsi-nominal", "--log", rec, "--out", out] + level + list(extra))
    check(rc in (0, 1), f"capture rc {rc}: {err}")
    return rc, json.loads(stdout), out


def pose_counts(path):
    return [[float(r[f"ch{c}"]) for c in range(18, 27)] for r in csv.DictReader(open(path))]


def test_capture_in_seconds_at_50hz_and_1khz():
    """The same 14 holds (1 s each, 0.5 s moves) recorded at 50 Hz and at 1 kHz give the same
    14 poses, each within the noise of the other (averages of 50 and 1000 samples)."""
    with tempfile.TemporaryDirectory() as tmp:
        slow = simulate(tmp, "r50.csv", ["--poses", "14", "--hold", "50", "--move", "25", "--seed", "8"])
        fast = simulate(tmp, "r1k.csv", ["--poses", "14", "--hold", "1000", "--move", "500", "--rate", "1000",
                                         "--seed", "8"])
        _, a, pa = capture(tmp, slow, "p50.csv")
        _, b, pb = capture(tmp, fast, "p1k.csv")
        check(a["still_poses"] == b["still_poses"] == 14 and a["poses"] == b["poses"] == 14, f"{a} {b}")
        for v, n in ((a, 50), (b, 1000)):  # the holds' noise (0.7 counts simulated) and length, for calibrate
            check(0.6 < v["noise_counts"] < 0.8 and n <= v["samples_per_pose"] < 1.05 * n, v)
        sigma = math.sqrt((0.7 ** 2 + 1 / 12) * (1 / 50 + 1 / 1000))  # of the difference of the two averages
        for x, y in zip(sorted(pose_counts(pa)), sorted(pose_counts(pb))):
            check(max(abs(u - v) for u, v in zip(x, y)) < 5 * sigma, f"poses differ beyond the noise: {x} {y}")
        # The same recording without time_s needs --rate, and gives the same poses.
        rows = list(csv.DictReader(open(fast)))
        bare = os.path.join(tmp, "bare.csv")
        with open(bare, "w", newline="") as f:
            w = csv.DictWriter(f, [k for k in rows[0] if k != "time_s"], extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)
        bad(["capture", "--model", "rsi-nominal", "--log", bare, "--out", os.path.join(tmp, "x.csv")], "--rate")
        bad(["capture", "--model", "rsi-nominal", "--log", fast, "--out", os.path.join(tmp, "x.csv"), "--rate", "50"],
            "time_s")
        _, c, pc = capture(tmp, bare, "pbare.csv", ["--rate", "1000"])
        check(c["poses"] == 14 and pose_counts(pc) == pose_counts(pb), f"--rate: {c}")


def test_capture_good_agrees_with_its_advice():
    with tempfile.TemporaryDirectory() as tmp:
        rec = simulate(tmp, "rec.csv", ["--poses", "40", "--hold", "30", "--move", "20", "--seed", "3"])
        for extra in ((), ("--max-poses", "12"), ("--max-poses", "30"), ("--level", "complete"), ("--hold", "2")):
            rc, v, _ = capture(tmp, rec, "p.csv", extra)
            check(v["good"] == (not v["advice"]) and rc == (0 if v["good"] else 1), f"{extra}: {v}")


def test_calibrate_prints_a_verdict_and_records_provenance():
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "d.csv", ["--poses", "60", "--seed", "6"])
        out, summary = os.path.join(tmp, "cal.yaml"), os.path.join(tmp, "s.json")
        rc, text, err = run(["calibrate", "--model", "rsi-nominal", "--level", "improved", "--log", log,
                             "--out", out, "--summary", summary])
        check(rc == 0, f"rc {rc}: {err}")
        for needle in ("level improved", "x the noise floor", "condition", "gauge", "not determined",
                       "noise_counts 0.7", "edge_sigma", "next", "hcd --model-file " + out, "--validate"):
            check(needle in text, f"verdict lacks {needle!r}: {text}")
        s = json.load(open(summary))
        v = s["verdict"]
        check(0.7 < v["fit"]["floor_ratio"] < 1.5, f"simulated noise, the true model's level: ratio {v['fit']}")
        check(v["condition_number"] <= v["condition_number_bar"] and not v["warnings"], v)
        check(v["determined"] + len(v["gauge"]) + len(v["undetermined"]) == len(s["parameters"]), v)
        check(set(v["gauge"]).isdisjoint(v["undetermined"]) and v["gauge"], "gauge and undetermined apart")
        check(s["std_errors"].keys() == s["parameters"].keys(), "standard errors stay")
        p = s["provenance"]
        check(p["source_model"] == "rsi-nominal" and p["level"] == "improved" and len(p["log_fnv1a64"]) == 16, p)
        model = open(out).read()
        check(model.startswith("# Calibrated by parakin calibrate") and p["log_fnv1a64"] in model, model[:300])
        check(f'name: "{p["model"]}"' in model and p["model"].startswith("rsi-nominal-improved-"), p["model"])
        rc, _, err = run(["model", "--model-file", out])
        check(rc == 0, f"the calibrated model file loads: {err}")


def test_calibrate_over_fitting_writes_nothing_without_force():
    """20 poses at the complete level: loud warnings, exit 1, nothing written; --force writes."""
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "d.csv", ["--poses", "20", "--seed", "3"], model="rsi-thesis-complete.yaml")
        rc, err, out, summary = calibrate(tmp, log, "complete", ["--report", os.path.join(tmp, "r.html")])
        check(rc == 1 and "WARNING: over-fitting" in err and "nothing written" in err, f"rc {rc}: {err}")
        check(not os.path.exists(out) and not os.path.exists(summary) and not os.path.exists(os.path.join(tmp, "r.html")),
              "nothing written")
        rc, err, out, summary = calibrate(tmp, log, "complete", ["--force"])
        check(rc == 0 and "WARNING: over-fitting" in err and os.path.exists(out), f"--force rc {rc}: {err}")
        v = json.load(open(summary))["verdict"]
        check(v["warnings"] and any("--level improved" in n for n in v["next"]), v)


def test_calibrate_scores_held_out_data():
    """--validate LOG and --folds K score the model on poses it was not fitted to, in the
    summary, the verdict and the report."""
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "d.csv", ["--poses", "60", "--seed", "6"])
        other = simulate(tmp, "v.csv", ["--poses", "30", "--seed", "7"])
        report = os.path.join(tmp, "r.html")
        out, summary = os.path.join(tmp, "cal.yaml"), os.path.join(tmp, "s.json")
        rc, text, err = run(["calibrate", "--model", "rsi-nominal", "--level", "improved", "--log", log, "--out", out,
                             "--summary", summary, "--report", report, "--validate", other, "--folds", "4"])
        check(rc == 0, f"rc {rc}: {err}")
        held = json.load(open(summary))["verdict"]["held_out"]
        check([h["source"] for h in held] == [other, "4-fold cross-validation"], held)
        check(held[0]["poses"] == 30 and all(0.5 < h["floor_ratio"] < 2 for h in held), held)
        check(text.count("held out") == 2 and "Held out" in open(report).read(), text)
        bad(["calibrate", "--model", "rsi-nominal", "--level", "improved", "--log", other, "--out", out,
             "--summary", summary, "--folds", "31"], "--folds")


def test_report_leads_with_the_verdict():
    """The report: verdict and next step first, level and unit, axis titles with units, and
    histogram bins per series (each over its own range)."""
    with tempfile.TemporaryDirectory() as tmp:
        log = simulate(tmp, "d.csv", ["--poses", "60", "--seed", "6"])
        report = os.path.join(tmp, "r.html")
        rc, err, _, _ = calibrate(tmp, log, "improved", ["--report", report])
        check(rc == 0, err)
        html = open(report).read()
        verdict, plots = html.index('id="verdict"'), html.index("<svg")
        check(verdict < html.index("Next step") < plots, "verdict and next step lead")
        check("level improved" in html and "unit <b>inch</b>" in html, "level and unit")
        titles = re.findall(r'class="axis-title"[^>]*>([^<]*)<', html)
        check("AB error (inch)" in titles and "pose (log order)" in titles and "AB error after (inch)" in titles, titles)
        hists = re.findall(r'<svg class="hist" data-series="(\w+)" data-bins="(\d+)"', html)
        check(len(hists) == 6 and {h[0] for h in hists} == {"before", "after"}, hists)
        ranges = re.findall(r'class="hist".*?>([-+][0-9.e-]+)</text>', html)
        check(len(set(ranges)) >= 2, f"after spans its own range, not the before's: {ranges}")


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
    failed = 0
    for name in argv[3:] or list(TESTS):
        try:
            TESTS[name]()
            print(f"ok   {name}")
        except Exception as e:  # noqa: BLE001 - report and go on
            failed += 1
            print(f"FAIL {name}: {type(e).__name__}: {e}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
