#!/usr/bin/env python3
"""Settled-window figures of one `etsdre simulate` output folder.

    scripts/settled_windows.py OUT [--windows 10:15,25:30,40:45]

For each window [a, b) it reads OUT/trajectory.csv (every tracked state `S` and its reference
`ref_S`) and OUT/samples.csv, and prints the mean |S - ref_S| over the trajectory rows with
a <= t < b, and how many of the samples with a <= t < b transmitted; then the same over all
windows together. Exit 2 on a missing file or column.
"""
import csv
import sys


def read(path):
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        sys.exit(f"settled_windows: {path}: {e.strerror}")
    head, body = rows[0], rows[1:]
    return head, [[float(v) for v in r] for r in body]


def main(argv):
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = argv[1]
    spec = "10:15,25:30,40:45"
    if len(argv) >= 4 and argv[2] == "--windows":
        spec = argv[3]
    try:
        windows = [tuple(float(x) for x in w.split(":")) for w in spec.split(",")]
    except ValueError:
        print(f"settled_windows: --windows: expected a:b,c:d,... (got {spec!r})", file=sys.stderr)
        return 2
    head, traj = read(f"{out}/trajectory.csv")
    shead, samples = read(f"{out}/samples.csv")
    refs = [(head.index(c[4:]), i, c[4:]) for i, c in enumerate(head) if c.startswith("ref_")]
    if not refs or "t" not in shead or "transmitted" not in shead:
        print(f"settled_windows: {out}: no ref_ column or samples.csv columns", file=sys.stderr)
        return 2
    it, itx = shead.index("t"), shead.index("transmitted")
    tot_err, tot_rows, tot_tx, tot_n = 0.0, 0, 0, 0
    for a, b in windows:
        rows = [r for r in traj if a - 1e-9 <= r[0] < b - 1e-9]
        smp = [s for s in samples if a - 1e-9 <= s[it] < b - 1e-9]
        tx = sum(int(s[itx]) for s in smp)
        for js, jr, name in refs:
            err = sum(abs(r[js] - r[jr]) for r in rows)
            mean = err / len(rows) if rows else float("nan")
            print(f"window [{a:g}, {b:g}): mean |{name} - ref| = {mean:.6g}, "
                  f"transmissions {tx} of {len(smp)} samples")
            tot_err += err
            tot_rows += len(rows)
        tot_tx += tx
        tot_n += len(smp)
    mean = tot_err / tot_rows if tot_rows else float("nan")
    print(f"all windows: mean |error| = {mean:.6g}, transmissions {tot_tx} of {tot_n} samples "
          f"({100.0 * tot_tx / max(tot_n, 1):.1f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
