#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""The bad-input sweep: tries each class of bad input against the built tools (parakin, hcd,
hcdctl) and prints a table of classes and outcomes (docs/limits.md).

usage: sweep.py PARAKIN HCD HCDCTL MODELS_DIR

Outcomes: clear error (non-zero exit, one line naming what was expected), unclear error
(non-zero exit, but not that line), crash (a signal, an abort), hang (no exit within the
time limit), lost file (a file the input must not change changed), accepted nonsense (exit 0
for input that must be refused), accepted (exit 0 for input that may be taken, checked).
Exit status 1 when any case crashed, hung, lost a file or accepted nonsense. The whole
sweep takes a few seconds; ctest runs it as sweep.
"""

import json
import os
import subprocess
import sys
import tempfile

Q = [[1.473550925, -2.203317106, 1.813900369],
     [1.365411446, -2.159415481, 1.601548489],
     [1.512361271, -2.431260684, 1.638358332]]
GOOD = json.dumps({"joints": Q}) + "\n"
FAILING = ("crash", "hang", "lost file", "accepted nonsense")


class Case:
    def __init__(self, klass, what, argv, expect, stdin=b"", stdout=None, guard=(), accept=None, timeout=30,
                 line_errors=None):
        self.klass, self.what, self.argv, self.expect = klass, what, argv, expect
        self.stdin, self.stdout, self.guard, self.accept = stdin, stdout, guard, accept
        self.timeout, self.line_errors = timeout, line_errors


def outcome(c):
    before = {}
    for path in c.guard:
        with open(path, "rb") as f:
            before[path] = f.read()
    stdin = c.stdin() if callable(c.stdin) else c.stdin
    if isinstance(stdin, str):
        stdin = stdin.encode()
    out_file = open(c.stdout, "w") if c.stdout else None
    try:
        p = subprocess.run(c.argv, input=stdin if isinstance(stdin, bytes) else None,
                           stdin=None if isinstance(stdin, bytes) else stdin,
                           stdout=out_file or subprocess.PIPE, stderr=subprocess.PIPE, timeout=c.timeout)
    except subprocess.TimeoutExpired:
        return "hang", ""
    finally:
        if out_file:
            out_file.close()
        if not isinstance(stdin, bytes) and stdin is not None:
            stdin.close()
    err = p.stderr.decode(errors="replace")
    out = (p.stdout or b"").decode(errors="replace")
    for path, text in before.items():
        if not os.path.exists(path) or open(path, "rb").read() != text:
            return "lost file", path
    if p.returncode < 0 or p.returncode >= 128 or "Check failed" in err or "terminate called" in err:
        return "crash", err[:120]
    if c.line_errors is not None:  # JSON lines: the error lines expected, the rest answered
        lines = [json.loads(l) for l in out.splitlines()]
        errors = [l.get("error", "") for l in lines if "error" in l]
        if len(lines) == c.line_errors[0] and errors and c.expect in errors[0]:
            return "clear error", errors[0][:100]
        return "unclear error", (out + err)[:120]
    if p.returncode == 0:
        if c.accept is not None:
            return ("accepted", "as checked") if c.accept(out) else ("accepted nonsense", out.strip()[:80])
        return "accepted nonsense", out.strip()[:80]
    first = err.splitlines()[0] if err else ""
    if err.count("\n") == 1 and c.expect in err:
        return "clear error", first[:100]
    return "unclear error", err[:120].replace("\n", " | ")


def cases(parakin, hcd, hcdctl, models, tmp):
    def p(*a):
        return [parakin] + list(a)

    def h(*a):
        return [hcd] + list(a)

    fifo = os.path.join(tmp, "fifo")
    os.mkfifo(fifo)
    precious = os.path.join(tmp, "precious.yaml")
    with open(os.path.join(models, "rsi-nominal.yaml")) as f:
        model_text = f.read()
    with open(precious, "w") as f:
        f.write(model_text)
    link = os.path.join(tmp, "link.yaml")
    os.symlink("precious.yaml", link)

    def model_with(old, new):
        path = os.path.join(tmp, "m%d.yaml" % len(os.listdir(tmp)))
        with open(path, "w") as f:
            f.write(model_text.replace(old, new, 1))
        return path

    def config_file(text):
        path = os.path.join(tmp, "hcd%d.yaml" % len(os.listdir(tmp)))
        with open(path, "w") as f:
            f.write(text)
        return path

    def log_with(cell):
        path = os.path.join(tmp, "log%d.csv" % len(os.listdir(tmp)))
        subprocess.run(p("simulate", "--model", "rsi-nominal", "--poses", "40", "--out", path), check=True)
        with open(path) as f:
            lines = f.read().splitlines()
        fields = lines[3].split(",")
        fields[2] = cell
        lines[3] = ",".join(fields)
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        return path

    mt = ["fdp", "--model", "example", "--miss-tolerance"]
    out = []
    for v in ("nan", "inf", "", "0x10", "1e5x", "1e999"):
        out.append(Case("number option", f"parakin fdp --miss-tolerance {v!r}", p(*mt, v), "not a number", GOOD))
        out.append(Case("number option", f"hcd --rate {v!r}", h("--rate", v, "--print-config"), "--rate: not a number"))
        out.append(Case("number option", f"hcd --false-alarm {v!r}", h("--false-alarm", v, "--print-config"),
                        "--false-alarm: not a number"))
        out.append(Case("number option", f"parakin monitor --false-alarm {v!r}",
                        p("monitor", "--model", "rsi-nominal", "--false-alarm", v), "--false-alarm: not a number"))
    out += [
        Case("number option", "hcd --filter-window 1.5 (an integer)", h("--filter-window", "1.5"), "not an integer"),
        Case("number option", "hcd --rate 1.5 honoured", h("--rate", "1.5", "--print-config"), "",
             accept=lambda o: "rate: 1.5\n" in o),
        Case("number option", "parakin survey --starts 1.5", p("survey", "--model", "rsi-nominal", "--starts", "1.5"),
             "not an integer"),
        Case("number option", "range shown readably", p(*mt, "-1"), "-1 not >= 0"),
        Case("number option", "hcd --rate 1e308", h("--rate", "1e308"), "--rate: 1e+308 not in [1, 10000]"),
        Case("number option", "hcd --sim-fault SIZE nan names the field", h("--sim-fault", "18:bias:nan:0"),
             '--sim-fault: SIZE not a number ("nan")'),
        Case("flag", "hcd unknown flag", h("--no-such-flag", "1"), "--no-such-flag: unknown flag"),
        Case("flag", "hcd flag without value", h("--rate"), "--rate: needs a value"),
        Case("flag", "parakin unknown subcommand", p("frobnicate"), 'unknown subcommand "frobnicate"'),
        Case("JSON lines", "id nested 100000 deep", p("fdp", "--model", "example"), "nested deeper than 64",
             ('{"id": ' + "[" * 100000 + "]" * 100000 + "}\n" + GOOD).encode(), line_errors=(2,)),
        Case("JSON lines", "500000 nested objects (screws)", p("screws", "--model", "rsi-nominal", "--actuated", "3-3-3"),
             "nested deeper than 64", ("{" * 500000 + "\n").encode(), line_errors=(1,)),
        Case("JSON lines", "a 2 MB line, then a good one", p("fdp", "--model", "example"), "longer than 1048576 bytes",
             (" " * 2000000 + "x\n" + GOOD).encode(), line_errors=(2,)),
        Case("JSON lines", "/dev/zero on stdin", p("fdp", "--model", "example"), "NUL byte",
             lambda: open("/dev/zero", "rb"), line_errors=(1,)),
        Case("JSON lines", "parakin monitor < /dev/zero", p("monitor", "--model", "rsi-nominal"), "a NUL byte",
             lambda: open("/dev/zero", "rb")),
        Case("JSON lines", "parakin monitor, a 1 MB counts line", p("monitor", "--model", "rsi-nominal"),
             "longer than 65536 bytes", ("time_s," + ",".join("ch%d" % c for c in range(18, 27)) + "\n" + "1" * 1000000
                                         + "\n").encode()),
        Case("output", "fdp > /dev/full", p("fdp", "--model", "example"), "cannot write to stdout", GOOD.encode(),
             stdout="/dev/full"),
        Case("output", "ik > /dev/full", p("ik", "--model", "rsi-nominal"), "cannot write to stdout",
             b'{"rpy": [0, 0, 0], "position": [0, 0, -2.666]}\n', stdout="/dev/full"),
        Case("file", "model file /dev/zero", p("fdp", "--model-file", "/dev/zero"), "not a regular file"),
        Case("file", "model file /dev/urandom", p("fdp", "--model-file", "/dev/urandom"), "not a regular file"),
        Case("file", "model file a directory", p("fdp", "--model-file", tmp), "not a regular file (a directory)"),
        Case("file", "model file a FIFO", p("fdp", "--model-file", fifo), "not a regular file (a FIFO)"),
        Case("file", "calibrate --log /dev/zero", p("calibrate", "--model", "rsi-nominal", "--level", "original",
             "--log", "/dev/zero", "--out", os.path.join(tmp, "c.yaml"), "--summary", os.path.join(tmp, "s.json")),
             "not a regular file"),
        Case("file", "capture --log /dev/urandom", p("capture", "--model", "rsi-nominal", "--log", "/dev/urandom",
             "--out", os.path.join(tmp, "c.csv")), "not a regular file"),
        Case("file", "hcd --model-file /dev/zero", h("--model-file", "/dev/zero", "--print-config"), "not a regular file"),
        Case("file", "hcd --config a directory", h("--config", tmp), tmp),
        Case("config file", "hcd --config with a second YAML document",
             h("--config", config_file("rate: 1000\n---\nrate: 2000\n"), "--print-config"),
             ":2: more than one YAML document"),
        Case("config file", "hcd --config with a stray ','", h("--config", config_file("rate: 1000\n,\n"), "--print-config"),
             ":2: end of map not found"),
        Case("output file", "model --out /dev/full", p("model", "--model", "example", "--out", "/dev/full"),
             "not a regular file (a character device)"),
        Case("output file", "calibrate --summary in a missing directory keeps --out",
             p("calibrate", "--model", "rsi-nominal", "--level", "original", "--log", os.path.join(models, "..", "README.md"),
               "--out", precious, "--summary", "/nonexistent/dir/s.json"), "nothing written", guard=[precious]),
        Case("output file", "calibrate --out X --summary X", p("calibrate", "--model", "rsi-nominal", "--level", "original",
             "--log", "x.csv", "--out", precious, "--summary", precious), "the same file", guard=[precious]),
        Case("output file", "calibrate --out L --summary T, L a symlink to T",
             p("calibrate", "--model", "rsi-nominal", "--level", "original", "--log", "x.csv", "--out", link,
               "--summary", precious), "the same file", guard=[precious]),
        Case("output file", "model --out a symlink writes the target", p("model", "--model", "rsi-nominal", "--out", link),
             "", accept=lambda o: os.path.islink(link) and open(precious).read() == model_text),
        Case("model value", "a link of 1e308", p("fdp", "--model-file", model_with(", a: 0", ", a: 1e308")), "not a plausible length"),
        Case("model value", "an angle of 1e6", p("fdp", "--model-file", model_with("alpha: 0", "alpha: 1e6")),
             "not a plausible angle"),
        Case("model value", "a gain of 1e9", p("fdp", "--model-file", model_with("gain: -0.002835", "gain: 1e9")),
             "not a plausible gain"),
        Case("model value", "a zero gain on a wired channel", p("fdp", "--model-file", model_with("gain: -0.002835", "gain: 0")),
             "zero on a wired channel"),
        Case("model value", 'version: "1"', p("fdp", "--model-file", model_with("version: 1", 'version: "1"')), "not an integer"),
        Case("model value", "name: 42", p("fdp", "--model-file", model_with('name: "rsi-nominal"', "name: 42")), "not a string"),
        Case("model value", "CRLF line ends accepted", p("model", "--model-file", model_with("\n", "\r\n")), "",
             accept=lambda o: "\nversion: 1\n" in o),
        Case("model value", "hcd --model-file with a 1e308 link", h("--model-file", model_with(", a: 0", ", a: 1e308"),
             "--print-config"), "not a plausible length"),
        Case("counts value", "calibration log cell 1e308", p("calibrate", "--model", "rsi-nominal", "--level", "original",
             "--log", log_with("1e308"), "--out", os.path.join(tmp, "c1.yaml"), "--summary", os.path.join(tmp, "s1.json")),
             ":4: ch19: counts beyond the converter's span"),
        Case("counts value", "calibration log cell 99999", p("calibrate", "--model", "rsi-nominal", "--level", "original",
             "--log", log_with("99999"), "--out", os.path.join(tmp, "c2.yaml"), "--summary", os.path.join(tmp, "s2.json")),
             ":4: ch19: counts beyond the converter's span"),
        Case("counts value", "--edges 1e308", p("calibrate", "--model", "rsi-nominal", "--level", "original", "--log", "x.csv",
             "--edges", "1e308,1,1", "--out", os.path.join(tmp, "c3.yaml"), "--summary", os.path.join(tmp, "s3.json")),
             "--edges: expected three positive lengths"),
        Case("model choice", "simulate --model example (no sensors)", p("simulate", "--model", "example", "--poses", "5",
             "--out", os.path.join(tmp, "e.csv")), "no sensors wired"),
        Case("model choice", "calibrate --model example (no sensors)", p("calibrate", "--model", "example", "--level",
             "original", "--log", "x.csv", "--out", os.path.join(tmp, "c4.yaml"), "--summary", os.path.join(tmp, "s4.json")),
             "no sensors wired"),
        Case("model choice", "a shipped model by name", p("model", "--model", "rsi-thesis-complete"), "",
             accept=lambda o: 'name: "rsi-thesis-complete"' in o),
        Case("model choice", "an unknown model name", p("fdp", "--model", "nope"), "unknown model"),
        Case("output", "survey > /dev/full", p("survey", "--model", "rsi-nominal", "--quick", "--starts", "2"),
             "cannot write to stdout", stdout="/dev/full", timeout=120),
        Case("hcdctl", "hcdctl --socket at a regular file", [hcdctl, "--socket", precious, "status"],
             "not a socket (a regular file", guard=[precious]),
        Case("hcdctl", "hcdctl --socket at a directory", [hcdctl, "--socket", tmp, "status"], "not a socket (a directory"),
        Case("hcdctl", "hcdctl --socket without its value", [hcdctl, "--socket"], "--socket: needs a value"),
        Case("hcdctl", "hcdctl unknown flag (not sent)", [hcdctl, "--socket", precious, "--frobnicate", "status"],
             "--frobnicate: unknown flag"),

    ]
    return out


def main(argv):
    args = argv[1:]
    if len(args) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    parakin, hcd, hcdctl, models = args
    with tempfile.TemporaryDirectory() as tmp:
        results = []
        for c in cases(parakin, hcd, hcdctl, models, tmp):
            results.append((c, *outcome(c)))
        print_table(results, tmp)
    return 1 if any(o in FAILING for _, o, _ in results) else 0


def print_table(results, tmp):
    width = max(len(c.what) for c, _, _ in results)
    print(f"| {'class':<14} | {'input':<{width}} | {'outcome':<17} | detail |")
    print(f"|{'-' * 16}|{'-' * (width + 2)}|{'-' * 19}|--------|")
    for c, o, detail in results:
        detail = detail.replace("\n", " ").replace("|", "/").replace(tmp, "TMP")
        print(f"| {c.klass:<14} | {c.what:<{width}} | {o:<17} | {detail} |")
    counts = {}
    for _, o, _ in results:
        counts[o] = counts.get(o, 0) + 1
    print("\n" + ", ".join(f"{n} {o}" for o, n in sorted(counts.items())) + f" of {len(results)} cases")


if __name__ == "__main__":
    sys.exit(main(sys.argv))
