#!/usr/bin/env python3
"""Can a fin within its stops follow the last depth step of a Monte Carlo ROV draw?

    /usr/bin/python3 scripts/fin_limited_step.py RUNS_CSV RUN [--from -2.5 --to -3.5
        --reach 10 --window 5 --band 0.1 --starts 3 --seed 1]

RUNS_CSV is the runs.csv of `etsdre montecarlo` on an ROV scenario, RUN a row's `run`. The
plant of that row (the ROV equations of models/rov.h, written out here independently of the C++
model) starts at rest at its trim at z = FROM (w, theta and the fin solved from the heave, pitch
and depth-rate balance; printed beside runs.csv's trim_fin_angle as a cross-check of FindTrim).
The fin is piecewise constant over 0.2 s pieces within +-45 deg for REACH + WINDOW seconds
(classical RK4, 5 steps per piece), and the script minimizes

    s = max over the samples of [REACH, REACH + WINDOW] of |z - TO|

first over the "stop, then trim" histories (the fin at one stop for k pieces, then at the trim
angle; every k), then by SLSQP (scipy) from the best two of those, from the constant trim and
from STARTS random histories. s <= BAND is a witness that the step can be followed into the band
(the run's "track" criterion over the last window, from rest at the previous set-point); s > BAND
from every start is evidence, not a proof, that no admissible fin history can (SLSQP finds local
optima). Prints the trim, each start's s, and the best s. Exit 2 on bad arguments or a missing
run; needs numpy and scipy (Debian's /usr/bin/python3).
"""
import argparse
import csv
import sys

import numpy as np
from scipy.optimize import fsolve, minimize

LIMIT = np.pi / 4  # +-45 deg, Rov::InputBounds
PIECE, SUB = 0.2, 5


def plant(row):
    p = {k: float(row[k]) for k in row if k[0].isupper() or k in ("m", "v", "x_G", "z_G", "x_B",
                                                                     "z_B", "I_yy")}
    m, v, W, B0 = p["m"], p["v"], p["W"], p["B0"]
    M = np.array([[m - p["Z_wdot"], -m * p["x_G"] - p["Z_qdot"]],
                  [-m * p["x_G"] - p["M_wdot"], p["I_yy"] - p["M_qdot"]]])
    Mi = np.linalg.inv(M)
    b = Mi @ np.array([v * v * p["Z_vv"], v * v * p["M_vv"]])
    heave, pitch = W - B0, p["x_B"] * B0 - p["x_G"] * W
    righting = p["z_G"] * W - p["z_B"] * B0

    def f(x, u):
        w, q, _, th = x
        r0 = ((p["Z_wabsw"] * abs(w) + p["Z_vw"] * v) * w +
              (p["Z_qabsq"] * abs(q) + p["Z_vq"] * v + m * (p["z_G"] * q + v)) * q +
              heave * np.cos(th))
        r1 = ((p["M_wabsw"] * abs(w) + p["M_vw"] * v) * w +
              (p["M_qabsq"] * abs(q) + p["M_vq"] * v - m * (p["x_G"] * v + p["z_G"] * w)) * q +
              pitch * np.cos(th) - righting * np.sin(th))
        a = Mi @ np.array([r0, r1]) + b * u
        return np.array([a[0], a[1], w * np.cos(th) - v * np.sin(th), q])

    return f


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs_csv")
    ap.add_argument("run", type=int)
    ap.add_argument("--from", dest="z0", type=float, default=-2.5)
    ap.add_argument("--to", dest="z1", type=float, default=-3.5)
    ap.add_argument("--reach", type=float, default=10.0)
    ap.add_argument("--window", type=float, default=5.0)
    ap.add_argument("--band", type=float, default=0.1)
    ap.add_argument("--starts", type=int, default=3)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv[1:])
    try:
        with open(a.runs_csv, newline="") as fh:
            rows = [r for r in csv.DictReader(fh) if r.get("run") == str(a.run)]
    except OSError as e:
        print(f"fin_limited_step: {a.runs_csv}: {e.strerror}", file=sys.stderr)
        return 2
    if not rows or "trim_fin_angle" not in rows[0]:
        print(f"fin_limited_step: {a.runs_csv}: no run {a.run} with a trim_fin_angle column",
              file=sys.stderr)
        return 2
    row = rows[0]
    f = plant(row)
    sign = np.sign(float(row["trim_fin_angle"])) or 1.0
    w0, th0, u0 = fsolve(lambda y: f(np.array([y[0], 0, 0, y[1]]), y[2])[[0, 1, 2]],
                         [0.0, 0.0, 0.5 * sign])
    print(f"run {a.run}: trim fin {np.degrees(u0):.3f} deg (runs.csv "
          f"{np.degrees(float(row['trim_fin_angle'])):.3f}), w {w0:.3f} m/s, "
          f"theta {np.degrees(th0):.2f} deg")
    pieces = int(round((a.reach + a.window) / PIECE))
    first = int(round(a.reach / PIECE)) - 1  # z after piece k is z at (k + 1) PIECE
    h = PIECE / SUB

    def depth(U):
        x = np.array([w0, 0.0, a.z0, th0])
        zs = np.empty(pieces)
        for k, u in enumerate(U):
            for _ in range(SUB):
                k1 = f(x, u)
                k2 = f(x + h / 2 * k1, u)
                k3 = f(x + h / 2 * k2, u)
                k4 = f(x + h * k3, u)
                x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            zs[k] = x[2]
        return zs[first:] - a.z1

    def s_of(U):
        return float(np.max(np.abs(depth(U))))

    scan = []
    for k in range(pieces + 1):
        for side in (-1.0, 1.0):
            U = np.where(np.arange(pieces) < k, side * LIMIT, u0)
            scan.append((s_of(U), k, side, U))
    scan.sort(key=lambda t: t[0])
    print(f"  stop-then-trim: fin at {scan[0][2] * 45:+.0f} deg for {scan[0][1] * PIECE:.1f} s: "
          f"s = {scan[0][0]:.4f} m")
    rng = np.random.default_rng(a.seed)
    starts = [("stop-then-trim best", scan[0][3]), ("stop-then-trim second", scan[1][3]),
              ("constant trim", np.full(pieces, u0))]
    starts += [(f"random {i}", rng.uniform(-LIMIT, LIMIT, pieces)) for i in range(a.starts)]
    cons = [{"type": "ineq", "fun": lambda y: y[-1] - depth(y[:-1])},
            {"type": "ineq", "fun": lambda y: y[-1] + depth(y[:-1])}]
    best = scan[0][0]
    for name, U in starts:
        y0 = np.concatenate([U, [s_of(U)]])
        r = minimize(lambda y: y[-1], y0, method="SLSQP", constraints=cons,
                     bounds=[(-LIMIT, LIMIT)] * pieces + [(0, None)],
                     options={"maxiter": 300, "ftol": 1e-8})
        s = s_of(r.x[:-1])
        best = min(best, s)
        print(f"  SLSQP from {name}: s = {s:.4f} m ({r.nit} iterations)")
    verdict = "within" if best <= a.band else "outside"
    print(f"best s = {best:.4f} m: {verdict} the band {a.band} m")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
