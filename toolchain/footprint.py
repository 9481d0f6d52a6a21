#!/usr/bin/env python3
"""Footprint of MCU images: flash and RAM (arm-none-eabi-size), worst static stack depth (from the
call graphs gcc writes with -fstack-usage -fcallgraph-info=su, BRACELET_STACK_USAGE=ON), and whether
anything can take heap after start (the symbols linked in).

    footprint.py IMAGE.elf BUILD_DIR [IMAGE.elf BUILD_DIR ...]

Flash = .text + .ARM.exidx + .init_array + .data (its load copy); RAM = .data + .bss + .stack (the
fixed stack region of hal/mcu/ld/mps2.ld). Stack depth: the deepest call chain from Reset_Handler
over the .ci graphs of BUILD_DIR, each function counted with its own frame. Calls through a pointer
(the HAL's virtual functions) are taken as a call of the deepest HAL port method in the graph
(names matching INDIRECT_TARGETS); functions without a graph (libgcc soft float, newlib memcpy...)
count 0 and are listed. Exit 1 when a function's frame is dynamic, when the graph has recursion
reachable from the root (except the bounded recursions listed in BOUNDED_RECURSION, whose frame
is counted `bound` times), or when malloc is linked (newlib's reentrant entry points _malloc_r...
are allowed when hal/mcu's failing replacements define them: no libc allocator object in the
image's .map).
"""
import glob
import os
import re
import subprocess
import sys

INDIRECT_TARGETS = re.compile(r"(SpiPort|I2cPort|GpioPort|ClockPort|semihost4Link)")
HEAP_SYMBOLS = ("malloc", "_malloc_r", "calloc", "realloc", "_Znwj", "_Znaj")
REENTRANT_HEAP = ("_malloc_r", "_calloc_r", "_realloc_r", "_free_r")
LIBC_ALLOCATOR = re.compile(r"lib_a-(nano-)?mallocr\.o")
# Recursions known to be bounded: function -> (bound on its nesting, why).
BOUNDED_RECURSION = {
    "_ZN8bracelet6dw10006TwrTag14begin_exchangeEv": (
        8, "an exchange that fails at once ends and begins the next anchor's: at most "
           "TagParams::n_anchors <= kMaxAnchors = 8 nested (drivers/dw1000/twr.cpp)"),
}


def sections(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", elf], check=True, capture_output=True,
                         text=True).stdout
    sizes = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) >= 3 and f[0].startswith(".") and f[1].isdigit():
            sizes[f[0]] = int(f[1])
    return sizes


def key(title):
    # gcc prefixes some definitions with their file ("/path/x.cpp:_ZN..."); the callers name them
    # without it. Complete-object constructors/destructors (C1/D1) are aliases of C2/D2.
    if title.startswith("/") and ":" in title:
        title = title.rsplit(":", 1)[1]
    return re.sub(r"([CD])1E", r"\g<1>2E", title)


def load_graph(build_dir):
    frames, edges, dynamic = {}, {}, set()
    node_re = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
    edge_re = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
    for ci in glob.glob(os.path.join(build_dir, "**", "*.ci"), recursive=True):
        if "CompilerId" in ci:
            continue
        with open(ci, errors="replace") as f:
            for line in f:
                m = node_re.match(line)
                if m:
                    t, label = m.groups()
                    t = key(t)
                    s = re.search(r"(\d+) bytes \((\w[\w,]*)\)", label)
                    if s:
                        frames[t] = max(frames.get(t, 0), int(s.group(1)))
                        if s.group(2) != "static":
                            dynamic.add(t)
                    continue
                m = edge_re.match(line)
                if m:
                    edges.setdefault(key(m.group(1)), set()).add(key(m.group(2)))
    return frames, edges, dynamic


def worst_depth(root, frames, edges):
    memo, unknown, recursion = {}, set(), []
    indirect = [t for t in frames if INDIRECT_TARGETS.search(t)]

    def depth(fn, path):
        if fn in memo:
            return memo[fn]
        if fn in path:
            if fn not in BOUNDED_RECURSION:
                recursion.append(" -> ".join(list(path[path.index(fn):]) + [fn]))
            return 0, [fn]
        if fn == "__indirect_call":
            callees = indirect
            own = 0
        else:
            if fn not in frames:
                unknown.add(fn)
                return 0, [fn]
            callees = edges.get(fn, ())
            own = frames[fn] * (BOUNDED_RECURSION[fn][0] if fn in BOUNDED_RECURSION else 1)
        best, chain = 0, []
        for c in callees:
            d, ch = depth(c, path + [fn])
            if d > best:
                best, chain = d, ch
        memo[fn] = (own + best, [fn] + chain)
        return memo[fn]

    total, chain = depth(root, [])
    return total, chain, unknown, recursion


def demangle(names):
    if not names:
        return []
    out = subprocess.run(["arm-none-eabi-c++filt"], input="\n".join(names), capture_output=True,
                         text=True).stdout
    return out.splitlines()


def report(elf, build_dir):
    ok = True
    s = sections(elf)
    flash = sum(s.get(k, 0) for k in (".text", ".ARM.exidx", ".ARM.extab", ".init_array", ".data"))
    ram = sum(s.get(k, 0) for k in (".data", ".bss", ".stack"))
    name = os.path.basename(elf)
    print(f"{name}: flash {flash} bytes (.text {s.get('.text', 0)}, .data {s.get('.data', 0)}), "
          f"RAM {ram} bytes (.data {s.get('.data', 0)}, .bss {s.get('.bss', 0)}, "
          f"stack region {s.get('.stack', 0)})")
    nm = subprocess.run(["arm-none-eabi-nm", elf], check=True, capture_output=True,
                        text=True).stdout
    syms = {l.split()[-1] for l in nm.splitlines() if l.split()}
    heap = [h for h in HEAP_SYMBOLS if h in syms]
    map_path = os.path.splitext(elf)[0] + ".map"
    libc_alloc = False
    if os.path.exists(map_path):
        with open(map_path, errors="replace") as f:
            libc_alloc = bool(LIBC_ALLOCATOR.search(f.read()))
    replaced = os.path.exists(map_path) and not libc_alloc
    if replaced:
        heap = [h for h in heap if h not in REENTRANT_HEAP]
    if heap:
        ok = False
        print(f"{name}: heap: FAIL, linked: {' '.join(heap)}")
    else:
        repl = ("; newlib's _malloc_r... replaced by failing ones"
                if replaced and "_malloc_r" in syms else "")
        print(f"{name}: heap: none linked (no malloc/new{repl}; _sbrk "
              f"{'fails always' if '_sbrk' in syms else 'absent'})")
    frames, edges, dynamic = load_graph(build_dir)
    if not frames:
        print(f"{name}: stack: no call graphs in {build_dir} (configure with -DBRACELET_STACK_USAGE=ON)")
        return False
    total, chain, unknown, recursion = worst_depth("Reset_Handler", frames, edges)
    reach = set()
    stack = ["Reset_Handler"]
    while stack:
        f = stack.pop()
        if f in reach:
            continue
        reach.add(f)
        stack.extend(edges.get(f, ()))
        if f == "__indirect_call":
            stack.extend(t for t in frames if INDIRECT_TARGETS.search(t))
    dyn = sorted(dynamic & reach)
    print(f"{name}: worst static stack depth {total} bytes from Reset_Handler over "
          f"{len(chain)} frames (region {s.get('.stack', 0)} bytes); deepest chain:")
    for fn, d in zip(chain, demangle(chain)):
        print(f"    {frames.get(fn, 0):5d}  {d[:110]}")
    if dyn:
        ok = False
        print(f"{name}: stack: FAIL, dynamic frames: {' '.join(demangle(dyn))}")
    if recursion:
        ok = False
        print(f"{name}: stack: FAIL, recursion: {recursion[0]}")
    for fn in sorted(BOUNDED_RECURSION.keys() & reach):
        bound, why = BOUNDED_RECURSION[fn]
        print(f"{name}: stack: bounded recursion of {demangle([fn])[0]} counted {bound} times "
              f"({why})")
    ext = sorted(u for u in unknown if u != "__indirect_call")
    print(f"{name}: {len(ext)} callees without a call graph (library code, counted 0): "
          f"{' '.join(ext[:12])}{' ...' if len(ext) > 12 else ''}")
    if total > s.get(".stack", 0):
        ok = False
        print(f"{name}: stack: FAIL, worst depth exceeds the stack region")
    return ok


def main(argv):
    if len(argv) < 3 or len(argv) % 2 == 0:
        sys.stderr.write(__doc__)
        return 2
    ok = True
    for i in range(1, len(argv), 2):
        ok = report(argv[i], argv[i + 1]) and ok
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
