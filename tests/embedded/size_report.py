#!/usr/bin/env python3
"""Code size of a firmware, from its GNU ld map file (-Wl,-Map): the bytes each input file
(each crate of the Rust library, each C library, the firmware's own C) put into flash
(.vectors, .text, .rodata, .ARM.exidx, the .data image) and RAM (.data, .bss, .uninit).

  size_report.py FIRMWARE.map [--markdown]
"""
import re
import sys
from collections import defaultdict

FLASH = {".vectors", ".text", ".rodata", ".ARM.exidx"}
RAM = {".bss", ".uninit"}  # .data counts in both


def origin(path):
    m = re.search(r"lib(\w+)\.a\((.+)\)$", path)
    if m:
        archive, member = m.groups()
        if archive in ("fsmc_capi", "fsmc"):
            crate = member.split("-")[0]
            return f"Rust: {crate}"
        return f"C: lib{archive}.a (newlib/gcc)" if archive in ("c", "m", "gcc", "g", "nosys") else f"lib{archive}.a"
    if path.endswith(".o"):
        return "C: firmware objects"
    return path


def parse(path):
    sizes = defaultdict(lambda: defaultdict(int))
    out_section = None
    pending = None
    started = False
    with open(path) as fh:
        for line in fh:
            if line.startswith("Linker script and memory map"):
                started = True
                continue
            if not started:
                continue
            m = re.match(r"^(\.[\w.]+)\s", line)
            if m:
                out_section = m.group(1)
                continue
            m = re.match(r"^ (\.[^\s]+|COMMON)\s*$", line)
            if m:
                pending = m.group(1)
                continue
            m = re.match(r"^ (?:(\.[^\s]+|COMMON)\s+)?\s*0x[0-9a-f]+\s+0x([0-9a-f]+)\s+(\S.*)$", line)
            if m and (m.group(1) or pending) and out_section:
                size = int(m.group(2), 16)
                sizes[origin(m.group(3).strip())][out_section] += size
                pending = None
                continue
            pending = None
    return sizes


def main():
    args = sys.argv[1:]
    if not args:
        print(__doc__)
        return 2
    sizes = parse(args[0])
    rows = []
    for who, secs in sizes.items():
        text = secs.get(".text", 0) + secs.get(".vectors", 0) + secs.get(".ARM.exidx", 0)
        rodata = secs.get(".rodata", 0)
        data = secs.get(".data", 0)
        bss = secs.get(".bss", 0) + secs.get(".uninit", 0)
        if text + rodata + data + bss:
            rows.append((who, text, rodata, data, bss))
    rows.sort(key=lambda r: -(r[1] + r[2]))
    total = [sum(r[i] for r in rows) for i in range(1, 5)]
    lib = [sum(r[i] for r in rows if r[0].startswith("Rust")) for i in range(1, 5)]
    print(f"{'from':<34} {'text':>8} {'rodata':>8} {'data':>6} {'bss':>6}   flash = text+rodata+data, RAM = data+bss")
    for who, *v in rows:
        print(f"{who:<34} {v[0]:>8} {v[1]:>8} {v[2]:>6} {v[3]:>6}")
    print(f"{'the Rust library (all crates)':<34} {lib[0]:>8} {lib[1]:>8} {lib[2]:>6} {lib[3]:>6}   flash {lib[0] + lib[1] + lib[2]} B, RAM {lib[2] + lib[3]} B")
    print(f"{'whole firmware':<34} {total[0]:>8} {total[1]:>8} {total[2]:>6} {total[3]:>6}   flash {total[0] + total[1] + total[2]} B, RAM {total[2] + total[3]} B (+ stack)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
