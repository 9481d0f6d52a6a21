#!/ usr / bin / env python3
"""Compares the arm node records of a target (binary NodeRecords, firmware/app node_record.hpp, as
the MCU image or `bracelet` with output.format = binary writes them) with host-sim's replay of the
same trace (run-bundle's motionN/METHOD.csv: t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z).

    compare_records.py RECORDS.bin HOST.csv --tol-cm TOL [--label TEXT] [--units N]
    compare_records.py --summary A.json B.json --tol-cm TOL [--label TEXT]

Checks: every record framed and its CRC right, ticks 0, 1, 2, ... in order, as many records as
host rows; the largest |difference| of a unit position coordinate (upper arm, and forearm with
--units 2) within TOL cm. Prints the largest difference per unit; exit 0 when within, 1 otherwise.
--summary: two run-bundle summary.json files (rows {motion, unit, method, axis, rmse_cm}): the same
rows, every rmse_cm within TOL cm of the other's.
"""
import json
import argparse
import struct
import sys

MAGIC = b"BN"
VERSION = 1
PAYLOAD = 100
RECORD = 4 + PAYLOAD + 2
UNIT = struct.Struct("<4f3f3fH")


def crc16(data):
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def read_records(path):
    data = open(path, "rb").read()
    if len(data) % RECORD:
        raise ValueError(f"{path}: {len(data)} bytes is not a whole number of {RECORD}-byte records")
    out = []
    for i in range(0, len(data), RECORD):
        r = data[i:i + RECORD]
        n = i // RECORD
        if r[:2] != MAGIC or r[2] != VERSION or r[3] != PAYLOAD:
            raise ValueError(f"{path}: record {n}: bad magic, version or length")
        if crc16(r[:4 + PAYLOAD]) != struct.unpack_from("<H", r, 4 + PAYLOAD)[0]:
            raise ValueError(f"{path}: record {n}: CRC mismatch")
        tick, t_us, method, units, flags = struct.unpack_from("<IQBBH", r, 4)
        if tick != n:
            raise ValueError(f"{path}: record {n} has tick {tick}")
        pos = []
        for u in range(2):
            f = UNIT.unpack_from(r, 4 + 16 + u * UNIT.size)
            pos.append(f[4:7])
        out.append((tick, t_us, pos))
    return out


def read_host(path):
    with open(path) as f:
        lines = f.read().split("\n")
    if lines[0] != "t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z":
        raise ValueError(f"{path}:1: not a host-sim estimate csv")
    rows = []
    for n, ln in enumerate(lines[1:], start=2):
        if not ln:
            continue
        v = [float(x) for x in ln.split(",")]
        if len(v) != 7:
            raise ValueError(f"{path}:{n}: 7 fields expected")
        rows.append((v[1:4], v[4:7]))
    return rows


def compare_summaries(a_path, b_path, tol, label):
    def rows(path):
        with open(path) as f:
            d = json.load(f)
        out = {}
        for r in d:
            out[(r["motion"], r["unit"], r["method"], r["axis"])] = float(r["rmse_cm"])
        return out

    try:
        a, b = rows(a_path), rows(b_path)
    except (OSError, ValueError, KeyError, TypeError) as e:
        print(f"compare_records: {e}", file=sys.stderr)
        return 1
    if set(a) != set(b) or not a:
        print(f"compare_records: {label}: the summaries have different rows "
              f"({len(a)} and {len(b)})", file=sys.stderr)
        return 1
    key = max(a, key=lambda k: abs(a[k] - b[k]))
    d = abs(a[key] - b[key])
    ok = d <= tol
    print(f"  {label}: {len(a)} rows, largest RMSE difference {d:.4f} cm (motion {key[0]} "
          f"{key[1]} {key[2]} {key[3]}); tolerance {tol} cm: {'ok' if ok else 'EXCEEDED'}")
    return 0 if ok else 1


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--summary":
        ap = argparse.ArgumentParser()
        ap.add_argument("--summary", nargs=2, required=True)
        ap.add_argument("--tol-cm", type=float, required=True)
        ap.add_argument("--label", default="")
        a = ap.parse_args()
        return compare_summaries(a.summary[0], a.summary[1], a.tol_cm, a.label)
    ap = argparse.ArgumentParser()
    ap.add_argument("records")
    ap.add_argument("host")
    ap.add_argument("--tol-cm", type=float, required=True)
    ap.add_argument("--label", default="")
    ap.add_argument("--units", type=int, default=2)
    a = ap.parse_args()
    try:
        recs = read_records(a.records)
        host = read_host(a.host)
    except (OSError, ValueError) as e:
        print(f"compare_records: {e}", file=sys.stderr)
        return 1
    if len(recs) != len(host):
        print(f"compare_records: {a.label}: {len(recs)} records, host has {len(host)} rows",
              file=sys.stderr)
        return 1
    if not recs:
        print(f"compare_records: {a.label}: no records", file=sys.stderr)
        return 1
    worst = []
    for u in range(a.units):
        m, at = 0.0, 0
        for i, (r, h) in enumerate(zip(recs, host)):
            d = max(abs(r[2][u][k] - h[u][k]) for k in range(3)) * 100.0
            if d > m:
                m, at = d, i
        worst.append((m, at))
    ok = all(m <= a.tol_cm for m, _ in worst)
    names = ["upper arm", "forearm"]
    detail = ", ".join(f"{names[u]} {m:.4f} cm (tick {at})" for u, (m, at) in enumerate(worst))
    print(f"  {a.label}: {len(recs)} records, largest position difference {detail}; "
          f"tolerance {a.tol_cm} cm: {'ok' if ok else 'EXCEEDED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
