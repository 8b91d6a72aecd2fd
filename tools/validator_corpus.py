#!/usr/bin/env python3
"""Runs illume over glTF-Validator's own test assets and counts what happens (python3 standard library only).

    git -C /path/to/glTF-Validator archive HEAD test | tar -x -C /tmp/gltf-validator
    python3 tools/validator_corpus.py --illume target/release/illume --corpus /tmp/gltf-validator/test

Every test file there has a `<file>.report.json` beside it with the validator's verdict. For each file:

- `illume render FILE -o OUT.png --width 64 --height 64`, classified as
  rendered (exit 0, the image written), one-line error (non-zero exit, one line on stderr, no panic,
  no image left behind), or bad (a panic, several lines, a timeout, a signal, exit 0 without an image);
- `illume inspect FILE` (when the binary has it), classified the same way.

What must hold (the exit status is 1 otherwise): every file the validator reports without errors and
that has a scene (a non-empty `scenes` array) renders; every other file renders or gives a one-line
error, never a bad outcome; every validator-valid file inspects (inspect needs no scene).
The validator's files are third-party and not part of this repository.
"""

import argparse
import collections
import json
import os
import re
import struct
import subprocess
import sys
import tempfile


def gltf_json(path):
    """The file's JSON as an object, or None if it has none that parses."""
    data = open(path, "rb").read()
    if data[:4] == b"glTF":
        if len(data) < 20:
            return None
        length = struct.unpack("<I", data[12:16])[0]
        data = data[20 : 20 + length]
    try:
        value = json.loads(data.decode("utf-8-sig"))
    except (UnicodeDecodeError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def run(command, timeout):
    """(outcome, first stderr line): outcome is 'ok', 'error' (a one-line error) or 'bad: why'."""
    try:
        p = subprocess.run(command, capture_output=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "bad: timeout", ""
    err = p.stderr.decode("utf-8", "replace")
    lines = [line for line in err.splitlines() if line.strip()]
    first = lines[0] if lines else ""
    if p.returncode < 0:
        return "bad: signal %d" % -p.returncode, first
    if "panicked" in err:
        return "bad: panic", first
    if p.returncode == 0:
        return "ok", first
    if len(lines) != 1:
        return "bad: %d lines on stderr" % len(lines), first
    return "error", first


def reason(line, path):
    """An error line without the file's path, its numbers and quoted names blanked, to group files by cause."""
    line = re.sub(r"^illume: ", "", line)
    line = line.replace(path + ": ", "")
    line = re.sub(r"'[^']*'", "'…'", line)
    return re.sub(r"\d+", "N", line)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--illume", default="target/release/illume", help="the illume binary")
    ap.add_argument("--corpus", default="/tmp/gltf-validator/test", help="glTF-Validator's test/ folder")
    ap.add_argument("--timeout", type=float, default=120, help="seconds per command")
    ap.add_argument("--verbose", action="store_true", help="one line per file")
    a = ap.parse_args()

    reports = sorted(
        os.path.join(d, f) for d, _, files in os.walk(a.corpus) for f in files if f.endswith(".report.json")
    )
    if not reports:
        sys.exit("no .report.json files under %s" % a.corpus)
    has_inspect = subprocess.run([a.illume, "inspect", "--help"], capture_output=True).returncode == 0

    counts = collections.Counter()
    reasons = {"valid": collections.Counter(), "invalid": collections.Counter()}
    failures = []
    with tempfile.TemporaryDirectory() as out_dir:
        for n, report_path in enumerate(reports):
            path = report_path[: -len(".report.json")]
            if not os.path.exists(path):
                continue
            valid = json.load(open(report_path, encoding="utf-8"))["issues"]["numErrors"] == 0
            doc = gltf_json(path)
            scene = bool(doc and isinstance(doc.get("scenes"), list) and doc["scenes"])
            out = os.path.join(out_dir, "%d.png" % n)
            outcome, line = run([a.illume, "render", path, "-o", out, "--width", "64", "--height", "64"], a.timeout)
            if outcome == "error" and os.path.exists(out):
                outcome = "bad: an image left after an error"
            if outcome == "ok" and not os.path.exists(out):
                outcome = "bad: exit 0 without an image"
            if os.path.exists(out):
                os.remove(out)
            inspected = run([a.illume, "inspect", path], a.timeout)[0] if has_inspect else "-"
            group = "valid" if valid else "invalid"
            kind = "with a scene" if scene else "without a scene"
            counts[(group, kind, outcome)] += 1
            counts[(group, "inspect", inspected)] += 1
            if outcome != "ok":
                reasons[group][reason(line, path)] += 1
            must_render = valid and scene
            if outcome.startswith("bad") or (must_render and outcome != "ok") or (valid and has_inspect and inspected != "ok"):
                failures.append("%s: render %s, inspect %s: %s" % (os.path.relpath(path, a.corpus), outcome, inspected, line))
            if a.verbose:
                print("%-8s %-16s %-8s %-6s %s  %s" % (group, kind, outcome, inspected, os.path.relpath(path, a.corpus), line))

    print("illume: %s" % a.illume)
    print("corpus: %s (%d files with a validator report)" % (a.corpus, len(reports)))
    for group in ("valid", "invalid"):
        total = sum(c for (g, k, _), c in counts.items() if g == group and k != "inspect")
        print("validator %s (numErrors %s): %d" % (group, "= 0" if group == "valid" else "> 0", total))
        for kind in ("with a scene", "without a scene"):
            row = {o: c for (g, k, o), c in counts.items() if g == group and k == kind}
            print("  %-16s %4d: %s" % (kind, sum(row.values()), ", ".join("%s %d" % kv for kv in sorted(row.items()))))
        row = {o: c for (g, k, o), c in counts.items() if g == group and k == "inspect"}
        print("  %-16s %4s: %s" % ("inspect", "", ", ".join("%s %d" % kv for kv in sorted(row.items()))))
        print("  errors by cause:")
        for why, c in reasons[group].most_common():
            print("    %4d  %s" % (c, why))
    if failures:
        print("must hold, but does not (%d):" % len(failures))
        for f in failures:
            print("  " + f)
        sys.exit(1)
    print("every validator-valid file with a scene rendered; no panic, no multi-line error")


if __name__ == "__main__":
    main()
