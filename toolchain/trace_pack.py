#!/usr/bin/env python3
"""Packs a bus-traffic trace (text format v1, hal/replay/TRACE_FORMAT.md; .xz or .gz read
transparently) into the compact binary form the MCU replay backend reads
(hal/mcu/include/bracelet/hal/mcu/packed_replay.hpp, format BTP1), and cuts arm node traces.

    trace_pack.py IN.trace OUT.bin [--asm OUT.S SYMBOL]
    trace_pack.py --cut IN.trace OUT.trace --ticks N
    trace_pack.py --node-config ARM_DIR OUT.hpp

Pack: only the wiring is kept from the header: the IMU node's `device mpu9250` line (bus, cs or
addr, int_line), or the arm node's `device arm-bench` line (units, mpu_cs, mpu_int_line, dw_cs,
dw_irq_line: two comma-separated values each; packed as bus 2 with an 8-byte wiring block). Every
record is kept, in order.
Cut: the header and the records before the N+1-th data-ready wait of the upper-arm MPU-9250 (the
start of tick N of the arm node loop), then that wait answered end-of-trace (as a recording that
ends does): the node runs exactly N ticks on the cut trace, on any replay.
Node config: ARM_DIR/arm.json and ARM_DIR/anchors.csv (as host-sim reads them) as C++ constants
for the MCU image (namespace bracelet_mcu_config).
Errors name FILE:LINE and what is wrong; the exit code is then 1 and no output is written.
"""
import gzip
import json
import lzma
import struct
import sys

KINDS = {"spi": 1, "i2c-w": 2, "i2c-r": 3, "i2c-wr": 4, "gpio-set": 5, "gpio-get": 6,
         "gpio-wait": 7, "clock-now": 8, "clock-sleep": 9}
STATUS = {"ok": 0, "nack": 1, "timeout": 2, "bus-error": 3, "invalid-arg": 4, "not-open": 5,
          "diverged": 6, "end-of-trace": 7}
EDGES = {"rising": 0, "falling": 1, "both": 2}
FIELDS = {"spi": 5, "i2c-w": 3, "i2c-r": 4, "i2c-wr": 5, "gpio-set": 3, "gpio-get": 3,
          "gpio-wait": 5, "clock-now": 1, "clock-sleep": 1}


class PackError(Exception):
    pass


def varint(v):
    if v < 0:
        raise ValueError("negative varint")
    out = bytearray()
    while True:
        b = v & 0x7F
        v >>= 7
        if v:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def zigzag(v):
    return varint((v << 1) if v >= 0 else ((-v << 1) - 1))


def read_text(path):
    opener = lzma.open if path.endswith(".xz") else gzip.open if path.endswith(".gz") else open
    with opener(path, "rt", encoding="ascii", errors="strict") as f:
        return f.read()


def arm_wiring(kv, where):
    """The `device arm-bench` keys as (units, mpu_cs[2], mpu_int[2], dw_cs[2], dw_irq[2])."""
    try:
        units = int(kv.get("units", "2"), 0)
        vals = []
        for key in ("mpu_cs", "mpu_int_line", "dw_cs", "dw_irq_line"):
            if key not in kv:
                raise PackError(f"{where}: device arm-bench: no {key}=")
            v = [int(x, 0) for x in kv[key].split(",")]
            if len(v) != 2 or not all(0 <= x <= 255 for x in v):
                raise PackError(f"{where}: device arm-bench: {key}='{kv[key]}' (two values 0..255)")
            vals += v
    except ValueError as e:
        raise PackError(f"{where}: device arm-bench: bad number ({e})")
    if units not in (1, 2):
        raise PackError(f"{where}: device arm-bench: units={units} (1 or 2)")
    return units, vals


def pack(path):
    text = read_text(path)
    if not text.endswith("\n"):
        raise PackError(f"{path}: truncated (last line has no newline)")
    lines = text.split("\n")[:-1]
    where = lambda n: f"{path}:{n}"
    if not lines or lines[0] != "bracelet-trace 1":
        raise PackError(f"{where(1)}: not a version 1 trace (line 1 must be 'bracelet-trace 1')")
    wiring = None
    arm = None
    i = 1
    while i < len(lines) and lines[i] != "---":
        ln = lines[i]
        if ln.startswith("device arm-bench "):
            kv = dict(p.split("=", 1) for p in ln.split()[2:] if "=" in p)
            arm = arm_wiring(kv, where(i + 1))
        elif ln.startswith("device mpu9250 ") or ln == "device mpu9250":
            kv = dict(p.split("=", 1) for p in ln.split()[2:] if "=" in p)
            bus = kv.get("bus", "")
            try:
                if bus == "spi":
                    wiring = (0, int(kv.get("cs", "0"), 0))
                elif bus == "i2c":
                    wiring = (1, int(kv.get("addr", "0x68"), 0))
                else:
                    raise PackError(f"{where(i + 1)}: device mpu9250: bus='{bus}' (spi or i2c)")
                line_no = int(kv.get("int_line", "0"), 0)
            except ValueError as e:
                raise PackError(f"{where(i + 1)}: device mpu9250: bad number ({e})")
            if not (0 <= wiring[1] <= 255 and 0 <= line_no <= 255):
                raise PackError(f"{where(i + 1)}: device mpu9250: cs/addr/int_line beyond 255")
            wiring = (wiring[0], wiring[1], line_no)
        i += 1
    if i >= len(lines):
        raise PackError(f"{path}: truncated (no '---' line ending the header)")
    if wiring is None and arm is None:
        raise PackError(f"{path}: no 'device mpu9250' or 'device arm-bench' line in the header")
    i += 1
    body = bytearray()
    count = 0
    first_line = 0
    expected_line = None
    consecutive = True
    last_us = 0
    last_t = 0
    last_now = 0  # the clock never goes back: clock-now values, each line's edge times
    last_edge = {}
    prev_tx = {}
    ended = False
    for n in range(i, len(lines)):
        ln = lines[n]
        lno = n + 1
        if ended:
            raise PackError(f"{where(lno)}: text after 'end'")
        if not ln.strip() or ln.startswith("#"):
            continue
        f = ln.split()
        if f[0] == "end":
            if len(f) != 2 or int(f[1]) != count:
                raise PackError(f"{where(lno)}: 'end' count does not match {count} records")
            ended = True
            continue
        if len(f) < 2 or f[1] not in KINDS:
            raise PackError(f"{where(lno)}: unknown record kind '{f[1] if len(f) > 1 else ''}'")
        kind = f[1]
        args = f[2:]
        if len(args) != FIELDS[kind]:
            raise PackError(f"{where(lno)}: {kind} needs {FIELDS[kind]} fields, has {len(args)}")
        try:
            t = int(f[0])
        except ValueError:
            raise PackError(f"{where(lno)}: bad time '{f[0]}'")
        if t < last_t:
            raise PackError(f"{where(lno)}: time goes backwards ({t} < {last_t})")
        last_t = t
        if count == 0:
            first_line = lno
        elif lno != expected_line:
            consecutive = False
        expected_line = lno + 1

        def hexb(s):
            if s == "-":
                return b""
            try:
                if len(s) % 2:
                    raise ValueError
                return bytes.fromhex(s)
            except ValueError:
                raise PackError(f"{where(lno)}: bad hex '{s}'")

        def status(s):
            if s not in STATUS:
                raise PackError(f"{where(lno)}: unknown status '{s}'")
            return STATUS[s]

        def num(s):
            try:
                return int(s, 0)
            except ValueError:
                raise PackError(f"{where(lno)}: bad number '{s}'")

        def tx_part(data):
            # bit 7 of the record byte: the same bytes as the previous record of this kind
            rep = prev_tx.get(kind) == data
            prev_tx[kind] = data
            return (0x80 if rep else 0), (b"" if rep else data)

        k = KINDS[kind]
        out = bytearray()
        if kind == "spi":
            tx, rx, st = hexb(args[2]), hexb(args[3]), status(args[4])
            if st == 0 and len(rx) != len(tx):
                raise PackError(f"{where(lno)}: RX length {len(rx)} != TX length {len(tx)}")
            rep, txb = tx_part(tx)
            out += bytes([k | (st << 4) | rep, num(args[0]) & 0xFF]) + varint(num(args[1]))
            out += varint(len(tx)) + txb + (rx if st == 0 else b"")
        elif kind in ("i2c-w", "i2c-r", "i2c-wr"):
            addr = num(args[0])
            if not 0 <= addr <= 0x7F:
                raise PackError(f"{where(lno)}: address {args[0]} outside 0x00-0x7f")
            st = status(args[-1])
            if kind == "i2c-w":
                rep, txb = tx_part(hexb(args[1]))
                out += bytes([k | (st << 4) | rep, addr]) + varint(len(hexb(args[1]))) + txb
            else:
                w = hexb(args[1]) if kind == "i2c-wr" else b""
                rlen = num(args[-3])
                rx = hexb(args[-2])
                if st == 0 and len(rx) != rlen:
                    raise PackError(f"{where(lno)}: RX has {len(rx)} bytes, LEN is {rlen}")
                rep, txb = tx_part(w) if kind == "i2c-wr" else (0, b"")
                out += bytes([k | (st << 4) | rep, addr])
                if kind == "i2c-wr":
                    out += varint(len(w)) + txb
                out += varint(rlen) + (rx if st == 0 else b"")
        elif kind in ("gpio-set", "gpio-get"):
            lvl = num(args[1])
            if lvl not in (0, 1):
                raise PackError(f"{where(lno)}: level '{args[1]}' (0 or 1)")
            out += bytes([k | (status(args[2]) << 4)]) + varint(num(args[0])) + bytes([lvl])
        elif kind == "gpio-wait":
            if args[1] not in EDGES:
                raise PackError(f"{where(lno)}: unknown edge '{args[1]}'")
            st = status(args[4])
            out += bytes([k | (st << 4)]) + varint(num(args[0])) + bytes([EDGES[args[1]]])
            out += varint(num(args[2]))
            if st == 0:
                te = num(args[3])
                line = num(args[0])
                if te < last_edge.get(line, 0):
                    raise PackError(f"{where(lno)}: gpio-wait edge time {te} on line {line} is "
                                    f"before that line's previous edge ({last_edge[line]})")
                last_edge[line] = te
                out += zigzag(te - last_us)
                last_us = te
        elif kind == "clock-now":
            v = num(args[0])
            if v < last_now:
                raise PackError(f"{where(lno)}: clock-now value {v} is before the previous one "
                                f"({last_now})")
            last_now = v
            out += bytes([k]) + zigzag(v - last_us)
            last_us = v
        elif kind == "clock-sleep":
            out += bytes([k]) + varint(num(args[0]))
        body += out
        count += 1
    if not ended:
        raise PackError(f"{path}: truncated (no 'end' line)")
    if arm is not None:
        # bus 2: the arm node; byte 5 the units; the wiring block follows the 16-byte header
        header = b"BTP1" + bytes([2, arm[0], 0, 0])
        header += struct.pack("<II", count, first_line if consecutive else 0) + bytes(arm[1])
    else:
        header = b"BTP1" + bytes([wiring[0], wiring[1], wiring[2], 0])
        header += struct.pack("<II", count, first_line if consecutive else 0)
    return header + bytes(body), count


def cut(src, dst, ticks):
    """Writes the first `ticks` ticks of an arm node trace (see the module comment)."""
    lines = read_text(src).split("\n")
    try:
        sep = lines.index("---")
    except ValueError:
        raise PackError(f"{src}: truncated (no '---' line ending the header)")
    arm = None
    for n, ln in enumerate(lines[:sep]):
        if ln.startswith("device arm-bench "):
            arm = arm_wiring(dict(p.split("=", 1) for p in ln.split()[2:] if "=" in p),
                             f"{src}:{n + 1}")
    if arm is None:
        raise PackError(f"{src}: no 'device arm-bench' line in the header (not an arm node trace)")
    int_ua = arm[1][2]
    waits = 0
    out = lines[:sep + 1]
    count = 0
    for n in range(sep + 1, len(lines)):
        f = lines[n].split()
        if not f or f[0].startswith("#"):
            continue
        if f[0] == "end":
            break
        if len(f) >= 7 and f[1] == "gpio-wait" and int(f[2], 0) == int_ua:
            if waits == ticks:
                out.append(" ".join(f[:5] + ["0", "end-of-trace"]))
                out.append(f"end {count + 1}")
                with open(dst, "w", encoding="ascii") as g:
                    g.write("\n".join(out) + "\n")
                return count + 1
            waits += 1
        out.append(lines[n])
        count += 1
    raise PackError(f"{src}: the trace has {waits} upper-arm data-ready waits, fewer than "
                    f"--ticks {ticks} + 1")


def node_config(arm_dir, dst):
    """arm.json and anchors.csv of ARM_DIR as C++ constants."""
    path = f"{arm_dir}/arm.json"
    try:
        with open(path) as f:
            j = json.load(f)
    except (OSError, ValueError) as e:
        raise PackError(f"{path}: {e}")

    def vec(obj, key, ctx):
        v = obj.get(key) if isinstance(obj, dict) else None
        if not (isinstance(v, list) and len(v) == 3 and all(isinstance(x, (int, float)) for x in v)):
            raise PackError(f"{path}: {ctx}{key} must be an array of 3 numbers")
        return [float(x) for x in v]

    def pos(key):
        v = j.get(key)
        if not isinstance(v, (int, float)) or v <= 0:
            raise PackError(f"{path}: {key} must be a positive number")
        return float(v)

    units = j.get("units", {})
    arm = {"shoulder": vec(j, "shoulder_nominal_m", ""), "l_ua": pos("upper_arm_length_m"),
           "l_fa": pos("forearm_length_m")}
    for u in ("upper_arm", "forearm"):
        arm[u] = (vec(units.get(u), "offset_m", f"units.{u}."),
                  vec(units.get(u), "tag_offset_m", f"units.{u}."))
    apath = f"{arm_dir}/anchors.csv"
    try:
        with open(apath) as f:
            rows = [r.strip() for r in f.read().split("\n")]
    except OSError as e:
        raise PackError(f"{apath}: {e}")
    anchors = []
    for n, r in enumerate(rows[1:], start=2):
        if not r:
            continue
        try:
            anchors.append([float(x) for x in r.split(",")[1:4]])
        except ValueError:
            raise PackError(f"{apath}:{n}: bad number in '{r}'")
        if len(anchors[-1]) != 3:
            raise PackError(f"{apath}:{n}: needs id,x_m,y_m,z_m")
    if len(anchors) != 4:
        raise PackError(f"{apath}: the node ranges to exactly 4 anchors, the file has {len(anchors)}")
    v = lambda x: "{" + ", ".join(repr(c) for c in x) + "}"
    with open(dst, "w") as g:
        g.write(f"// generated by toolchain/trace_pack.py from {arm_dir}/arm.json, anchors.csv\n"
                "#pragma once\nnamespace bracelet_mcu_config {\n"
                f"constexpr double kShoulderNavM[3] = {v(arm['shoulder'])};\n"
                f"constexpr double kUpperArmLengthM = {arm['l_ua']!r};\n"
                f"constexpr double kForearmLengthM = {arm['l_fa']!r};\n"
                f"constexpr double kUaOffsetM[3] = {v(arm['upper_arm'][0])};\n"
                f"constexpr double kUaTagOffsetM[3] = {v(arm['upper_arm'][1])};\n"
                f"constexpr double kFaOffsetM[3] = {v(arm['forearm'][0])};\n"
                f"constexpr double kFaTagOffsetM[3] = {v(arm['forearm'][1])};\n"
                "constexpr double kAnchorsNavM[4][3] = {" + ", ".join(v(a) for a in anchors) +
                "};\n}  // namespace bracelet_mcu_config\n")


def main(argv):
    if len(argv) == 6 and argv[1] == "--cut" and argv[4] == "--ticks":
        try:
            n = cut(argv[2], argv[3], int(argv[5]))
        except ValueError:
            sys.stderr.write(f"trace_pack: --ticks '{argv[5]}' is not a number\n")
            return 2
        except (OSError, UnicodeError, PackError, EOFError, lzma.LZMAError) as e:
            sys.stderr.write(f"trace_pack: {e}\n")
            return 1
        print(f"trace_pack: {argv[3]}: {argv[5]} ticks, {n} records")
        return 0
    if len(argv) == 4 and argv[1] == "--node-config":
        try:
            node_config(argv[2], argv[3])
        except PackError as e:
            sys.stderr.write(f"trace_pack: {e}\n")
            return 1
        return 0
    if len(argv) not in (3, 6) or (len(argv) == 6 and (argv[3] != "--asm")):
        sys.stderr.write(__doc__)
        return 2
    try:
        blob, count = pack(argv[1])
    except (OSError, UnicodeError, PackError, EOFError, lzma.LZMAError) as e:
        sys.stderr.write(f"trace_pack: {e}\n")
        return 1
    with open(argv[2], "wb") as f:
        f.write(blob)
    if len(argv) == 6:
        sym = argv[5]
        with open(argv[4], "w") as f:
            f.write(f"/* generated by toolchain/trace_pack.py from {argv[1]} */\n"
                    f"  .section .rodata.{sym},\"a\"\n  .balign 4\n  .global {sym}\n{sym}:\n"
                    f"  .incbin \"{argv[2]}\"\n  .global {sym}_end\n{sym}_end:\n")
    print(f"trace_pack: {argv[1]}: {count} records, {len(blob)} bytes packed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
