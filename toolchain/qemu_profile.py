#!/usr/bin/env python3
"""Instruction profile of an MCU image run under QEMU, by function.

Run the image with the translation and execution log, then read the log:

  qemu-system-arm -M mps2-an386 -nographic -monitor none -serial none -icount shift=0 \
    -d in_asm,exec,nochain -D /tmp/qemu.log -semihosting-config \
    "enable=on,target=native,arg=bracelet-mcu,arg=/tmp/out.bin,arg=best" -kernel IMAGE.elf
  python3 toolchain/qemu_profile.py /tmp/qemu.log [--top N] | c++filt

Each executed translation block (an `exec` line; `nochain` makes QEMU log every execution) is
weighted by its number of guest instructions (from its `in_asm` listing) and summed by the symbol
QEMU names. The whole run is counted (start-up and alignment too), not only the timed ticks.
"""
import argparse
import collections
import re
import sys

EXEC = re.compile(r"\[[0-9a-f]+/([0-9a-f]+)/[^\]]*\]\s*(.*)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", help="QEMU log written with -d in_asm,exec,nochain")
    ap.add_argument("--top", type=int, default=40, help="functions to print (default 40)")
    a = ap.parse_args()
    size = {}  # translation block start -> guest instructions
    start, count = None, 0
    by_symbol = collections.Counter()
    total = 0
    try:
        f = open(a.log, errors="replace")
    except OSError as e:
        sys.exit(f"qemu_profile: {a.log}: {e.strerror}")
    with f:
        for n, line in enumerate(f, 1):
            if line.startswith("IN:"):
                start, count = None, 0
            elif line.startswith("0x") and ":" in line:
                pc = int(line.split(":")[0], 16)
                if start is None:
                    start = pc
                count += 1
            elif line.startswith("Trace"):
                if start is not None:
                    size[start], start = count, None
                m = EXEC.search(line)
                if not m:
                    sys.exit(f"qemu_profile: {a.log}:{n}: an exec line without [.../pc/...]")
                k = size.get(int(m.group(1), 16), 1)
                by_symbol[m.group(2).strip() or "?"] += k
                total += k
    if total == 0:
        sys.exit(f"qemu_profile: {a.log}: no executed blocks (was it run with -d in_asm,exec,nochain?)")
    print(f"{total} guest instructions")
    for sym, k in by_symbol.most_common(a.top):
        print(f"{k:12d} {100.0 * k / total:5.1f} %  {sym}")


if __name__ == "__main__":
    main()
