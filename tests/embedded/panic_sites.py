#!/usr/bin/env python3
"""Where a firmware can still call the panic machinery, by who wrote the check.

  panic_sites.py FIRMWARE.elf OUR_SOURCE_PREFIX...

Every `bl` to a core::panicking / bounds / unwrap / slice-index failure function is a call
site; addr2line -i gives its inline chain, and the first frame outside Rust's own `core`
source tells whose code the check is: ours (a file under one of the prefixes, e.g.
crates/capi/), a dependency
(e.g. nalgebra), or core itself (e.g. the float formatting's internal asserts). Exit status 1
if any site is ours: the library's own code must validate instead of panicking."""
import re
import subprocess
import sys
from collections import Counter

PANICKY = re.compile(r"bl\s+[0-9a-f]+ <(core::panicking::|core::option::unwrap_failed|core::result::unwrap_failed|core::slice::index::|core::panicking)")


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    elf, ours = sys.argv[1], sys.argv[2:]
    dis = subprocess.run(["arm-none-eabi-objdump", "-d", "-C", elf], capture_output=True, text=True, check=True).stdout
    sites = []
    function = "?"
    for line in dis.splitlines():
        m = re.match(r"^[0-9a-f]+ <(.*)>:$", line)
        if m:
            function = m.group(1)
            continue
        if PANICKY.search(line):
            addr = line.split(":")[0].strip()
            # Sites inside the panic machinery itself (core::panicking::*) are not call sites.
            if not function.startswith(("core::panicking", "core::option::unwrap_failed", "core::slice::index::")):
                sites.append((addr, function))
    if not sites:
        print("panic call sites: none")
        return 0
    out = subprocess.run(["arm-none-eabi-addr2line", "-i", "-a", "-e", elf] + ["0x" + a for a, _ in sites],
                         capture_output=True, text=True, check=True).stdout
    chains, current = {}, None
    for line in out.splitlines():
        if line.startswith("0x"):
            current = int(line, 16)
            chains[current] = []
        elif current is not None:
            chains[current].append(line)
    by_origin = Counter()
    ours_sites = []
    for addr, function in sites:
        frames = chains.get(int(addr, 16), [])
        origin = "core"
        for frame in frames:
            if "/library/core/" in frame or frame.startswith("??"):
                continue
            # A frame without a line number is code inlined from a dependency whose debug
            # information did not survive (e.g. nalgebra's view asserts): not attributable.
            if frame.endswith(":?"):
                origin = "unattributed (inlined, no line)"
            elif any(frame.startswith(p) or "/" + p in frame for p in ours):
                origin = "ours"
            else:
                m = re.search(r"registry/src/[^/]+/([A-Za-z0-9_-]+?)-\d", frame)
                origin = m.group(1) if m else frame.split(":")[0]
            break
        by_origin[origin] += 1
        if origin == "ours" or origin.startswith("unattributed"):
            ours_sites.append((addr, function, frames, origin))
    print("panic call sites by whose check it is: " + ", ".join(f"{k} {v}" for k, v in by_origin.most_common()))
    for addr, function, frames, origin in ours_sites:
        print(f"  {origin.upper() if origin == 'ours' else origin} at {addr} in {function}: {' <- '.join(frames)}")
    return 1 if any(origin == "ours" for *_, origin in ours_sites) else 0


if __name__ == "__main__":
    sys.exit(main())
