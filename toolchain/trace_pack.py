#!/usr/bin/env python3
"""Packs a bus-traffic trace (text format v1, host-sim/trace/TRACE_FORMAT.md) into the compact binary
form the MCU replay backend reads (hal/mcu/include/bracelet/hal/mcu/packed_trace.hpp, format BTP1).

    trace_pack.py IN.trace OUT.bin [--asm OUT.S --symbol NAME]

Only the IMU node's wiring is kept from the header (the `device mpu9250` line: bus, cs or addr,
int_line). Every record is kept, in order. Errors name FILE:LINE and what is wrong; the exit code is
then 1 and no output is written.
"""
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


def pack(path):
    with open(path, "r", encoding="ascii", errors="strict") as f:
        text = f.read()
    if not text.endswith("\n"):
        raise PackError(f"{path}: truncated (last line has no newline)")
    lines = text.split("\n")[:-1]
    where = lambda n: f"{path}:{n}"
    if not lines or lines[0] != "bracelet-trace 1":
        raise PackError(f"{where(1)}: not a version 1 trace (line 1 must be 'bracelet-trace 1')")
    wiring = None
    i = 1
    while i < len(lines) and lines[i] != "---":
        ln = lines[i]
        if ln.startswith("device mpu9250 ") or ln == "device mpu9250":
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
    if wiring is None:
        raise PackError(f"{path}: no 'device mpu9250' line in the header")
    i += 1
    body = bytearray()
    count = 0
    first_line = 0
    expected_line = None
    consecutive = True
    last_us = 0
    last_t = 0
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
                out += zigzag(te - last_us)
                last_us = te
        elif kind == "clock-now":
            v = num(args[0])
            out += bytes([k]) + zigzag(v - last_us)
            last_us = v
        elif kind == "clock-sleep":
            out += bytes([k]) + varint(num(args[0]))
        body += out
        count += 1
    if not ended:
        raise PackError(f"{path}: truncated (no 'end' line)")
    header = b"BTP1" + bytes([wiring[0], wiring[1], wiring[2], 0])
    header += struct.pack("<II", count, first_line if consecutive else 0)
    return header + bytes(body), count


def main(argv):
    if len(argv) not in (3, 6) or (len(argv) == 6 and (argv[3] != "--asm")):
        sys.stderr.write(__doc__)
        return 2
    try:
        blob, count = pack(argv[1])
    except (OSError, UnicodeError, PackError) as e:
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
