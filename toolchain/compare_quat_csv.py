#!/usr/bin/env python3
"""Compares two orientation CSVs (t_s,qw,qx,qy,qz, as `host-sim replay --out` writes them) row by
row: same number of rows, same t_s, and the angle between the two quaternions of each row.

    compare_quat_csv.py REFERENCE.csv OTHER.csv --tol-deg DEG [--label TEXT]

Prints the row count, the largest angle [deg] and its row, the largest component difference; exit 1
when a row count or a t_s differs or the largest angle exceeds DEG.
"""
import math
import sys


def load(path):
    rows = []
    with open(path) as f:
        head = f.readline().strip()
        if head != "t_s,qw,qx,qy,qz":
            raise ValueError(f"{path}:1: header '{head}', expected 't_s,qw,qx,qy,qz'")
        for n, line in enumerate(f, start=2):
            parts = line.strip().split(",")
            if len(parts) != 5:
                raise ValueError(f"{path}:{n}: {len(parts)} fields, expected 5")
            try:
                rows.append((parts[0], [float(x) for x in parts[1:]]))
            except ValueError:
                raise ValueError(f"{path}:{n}: not a number in '{line.strip()}'")
    return rows


def main(argv):
    args = argv[1:]
    tol = None
    label = ""
    pos = []
    i = 0
    while i < len(args):
        if args[i] == "--tol-deg" and i + 1 < len(args):
            tol = float(args[i + 1])
            i += 2
        elif args[i] == "--label" and i + 1 < len(args):
            label = args[i + 1] + ": "
            i += 2
        else:
            pos.append(args[i])
            i += 1
    if len(pos) != 2 or tol is None:
        sys.stderr.write(__doc__)
        return 2
    try:
        a, b = load(pos[0]), load(pos[1])
    except (OSError, ValueError) as e:
        print(f"{label}FAIL: {e}")
        return 1
    if len(a) != len(b) or not a:
        print(f"{label}FAIL: {pos[0]} has {len(a)} rows, {pos[1]} has {len(b)}")
        return 1
    worst, worst_row, worst_comp = 0.0, 0, 0.0
    for n, ((ta, qa), (tb, qb)) in enumerate(zip(a, b), start=2):
        if ta != tb:
            print(f"{label}FAIL: line {n}: t_s {ta} vs {tb}")
            return 1
        dot = abs(sum(x * y for x, y in zip(qa, qb)))
        na = math.sqrt(sum(x * x for x in qa))
        nb = math.sqrt(sum(x * x for x in qb))
        ang = math.degrees(2.0 * math.acos(min(1.0, dot / (na * nb))))
        if ang > worst:
            worst, worst_row = ang, n
        worst_comp = max(worst_comp, max(abs(x - y) for x, y in zip(qa, qb)))
    ok = worst <= tol
    print(f"{label}{'ok' if ok else 'FAIL'}: {len(a)} rows, max angle {worst:.3g} deg"
          f"{f' (line {worst_row})' if worst_row else ''}, max component diff {worst_comp:.3g}, "
          f"tolerance {tol:g} deg")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
