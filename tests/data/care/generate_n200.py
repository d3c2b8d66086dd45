#!/usr/bin/env python3
"""Writes two 200-state `etsdre care` inputs to DIR (run with /usr/bin/python3, numpy):
  n200_ok.json                A random, B1 random (200 x 51): a stabilizing solution exists
  n200_not_stabilizable.json  the same with an uncontrollable mode at +0.7 hidden by a random
                              orthogonal similarity: (A, B1) is not stabilizable
Both use Q = I (a scalar weight: "Q": 1) and R = 2 I ("R": 2). Usage: generate_n200.py DIR"""
import json
import sys

import numpy as np

n, m = 200, 51
rng = np.random.default_rng(2026)


def write(path, A, B1):
    with open(path, "w") as f:
        json.dump({"A": A.tolist(), "B1": B1.tolist(), "Q": 1, "R": 2}, f)


out = sys.argv[1]
A = rng.uniform(-1, 1, (n, n)) / np.sqrt(n)
B1 = rng.uniform(-1, 1, (n, m))
write(out + "/n200_ok.json", A, B1)
V, _ = np.linalg.qr(rng.uniform(-1, 1, (n, n)))
A0 = np.zeros((n, n))
A0[: n - 1, : n - 1] = rng.uniform(-1, 1, (n - 1, n - 1)) / np.sqrt(n - 1)
A0[n - 1, n - 1] = 0.7
B0 = np.zeros((n, m))
B0[: n - 1] = rng.uniform(-1, 1, (n - 1, m))
write(out + "/n200_not_stabilizable.json", V @ A0 @ V.T, V @ B0)
