#!/usr/bin/env python3
"""Compares a run's outputs with the golden copies: compare.py MANIFEST EXPECTED ACTUAL.

JSON files are compared as values after dropping every key named "seconds" (timing) and the
absolute scenario path of pareto.json; CSV and other text files line by line. A tolerance > 0
in the manifest compares numbers with that relative tolerance instead of as text.
Exit 0 when every file matches; otherwise each difference is printed and the exit is 1.
"""
import json
import math
import sys


def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k != "seconds"}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


def close(a, b, tol):
    if a == b:
        return True
    if tol <= 0:
        return False
    x, y = num(a) if not isinstance(a, (int, float)) else a, num(b) if not isinstance(b, (int, float)) else b
    if x is None or y is None or isinstance(a, bool) or isinstance(b, bool):
        return False
    if math.isnan(x) and math.isnan(y):
        return True
    return abs(x - y) <= tol * max(abs(x), abs(y), 1e-300)


def diff_values(a, b, tol, path, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'actual' if k in b else 'expected'}")
            else:
                diff_values(a[k], b[k], tol, f"{path}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: {len(a)} entries expected, {len(b)} found")
        for i, (x, y) in enumerate(zip(a, b)):
            diff_values(x, y, tol, f"{path}[{i}]", out)
    elif not close(a, b, tol):
        out.append(f"{path}: expected {a!r}, found {b!r}")


def load_json(p):
    v = strip(json.load(open(p)))
    if isinstance(v, dict) and isinstance(v.get("scenario"), str):
        v["scenario"] = v["scenario"].split("/scenarios/")[-1]
    return v


def diff_text(a, b, tol, out):
    la, lb = a.splitlines(), b.splitlines()
    if len(la) != len(lb):
        out.append(f"{len(la)} lines expected, {len(lb)} found")
    for i, (x, y) in enumerate(zip(la, lb)):
        if x == y:
            continue
        cx, cy = x.split(","), y.split(",")
        if tol > 0 and len(cx) == len(cy) and all(close(p, q, tol) for p, q in zip(cx, cy)):
            continue
        out.append(f"line {i + 1}: expected {x!r}, found {y!r}")


def main():
    manifest, expected, actual = sys.argv[1:4]
    bad = 0
    for line in open(manifest):
        line = line.split("#")[0].strip()
        if not line:
            continue
        rel, tol = line.split()[0], float(line.split()[1])
        e, a = f"{expected}/{rel}", f"{actual}/{rel}"
        out = []
        try:
            if rel.endswith(".json"):
                diff_values(load_json(e), load_json(a), tol, "$", out)
            else:
                diff_text(open(e).read(), open(a).read(), tol, out)
        except (OSError, ValueError) as err:
            out.append(str(err))
        if out:
            bad += 1
            print(f"DIFF {rel}:")
            for d in out[:20]:
                print("   ", d)
            if len(out) > 20:
                print(f"    ... {len(out) - 20} more")
        else:
            print(f"same {rel}")
    print(f"golden: {bad} of the files differ" if bad else "golden: all files identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
