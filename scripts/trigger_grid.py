#!/usr/bin/env python3
"""Trigger rules over a small grid of their parameters (docs/triggers.md).

For each scenario and rule setting: runs `etsdre simulate`, reads summary.json and samples.csv,
and prints transmissions (total and in the settled windows [10, 15), [25, 30), [40, 45)), J,
the reduction and J relative to the periodic run of the same scenario.

    python3 scripts/trigger_grid.py build/apps/etsdre [OUT_DIR] [--scenarios a.yaml,b.yaml]
"""
import csv
import json
import os
import subprocess
import sys
import tempfile

WINDOWS = [(10, 15), (25, 30), (40, 45)]
GRID = [("static", [])]
GRID += [("mixed", ["controller.trigger_floor=%g" % f]) for f in (1e-4, 1e-3, 1e-2, 0.1, 1.0)]
GRID += [("dynamic", ["controller.trigger_rate=%g" % l, "controller.trigger_theta=%g" % th])
         for l in (0.2, 1, 5) for th in (1, 10)]
GRID += [("predictive", ["controller.sigma=%g" % s, "controller.trigger_floor=%g" % f])
         for s in (0.1, 0.35, 0.7) for f in (0, 1e-3, 1e-2)]


def run(etsdre, scenario, sets, out):
    args = [etsdre, "simulate", scenario, "--out", out]
    for s in sets:
        args += ["--set", s]
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != 0:
        return None, p.stderr.strip().splitlines()[-1:]
    with open(os.path.join(out, "summary.json")) as f:
        summ = json.load(f)
    settled = 0
    with open(os.path.join(out, "samples.csv")) as f:
        for row in csv.DictReader(f):
            t = float(row["t"])
            if any(a - 1e-9 <= t < b - 1e-9 for a, b in WINDOWS):
                settled += int(row["transmitted"])
    return (summ["transmissions"], settled, summ["samples"], summ["cost"]), None


def main():
    etsdre = os.path.abspath(sys.argv[1])
    out_root = sys.argv[2] if len(sys.argv) > 2 and not sys.argv[2].startswith("--") else None
    scenarios = ["scenarios/rov-offset-free.yaml", "scenarios/rov-paper.yaml",
                 "scenarios/rov-fig7.yaml"]
    if "--scenarios" in sys.argv:
        scenarios = sys.argv[sys.argv.index("--scenarios") + 1].split(",")
    tmp = out_root or tempfile.mkdtemp()
    print("scenario,rule,parameters,transmissions,settled_transmissions,samples,"
          "reduction_percent,cost,cost_ratio_to_periodic")
    for sc in scenarios:
        name = os.path.splitext(os.path.basename(sc))[0]
        per, err = run(etsdre, sc, ["controller.trigger=periodic"], os.path.join(tmp, name, "p"))
        if per is None:
            print("%s,periodic,,failed %s" % (name, err))
            continue
        print("%s,periodic,,%d,%d,%d,0,%.4f,1" % (name, per[0], per[1], per[2], per[3]))
        for k, (rule, sets) in enumerate(GRID):
            res, err = run(etsdre, sc, ["controller.trigger_rule=" + rule] + sets,
                           os.path.join(tmp, name, str(k)))
            par = " ".join(s.split(".", 1)[1] for s in sets)
            if res is None:
                print("%s,%s,%s,failed %s" % (name, rule, par, err))
                continue
            tx, st, n, J = res
            print("%s,%s,%s,%d,%d,%d,%.2f,%.4f,%.4f" %
                  (name, rule, par, tx, st, n, 100.0 * (1 - tx / n), J, J / per[3]))


if __name__ == "__main__":
    main()
