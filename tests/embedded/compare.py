#!/usr/bin/env python3
"""Compares the outputs of the test programs between the Cortex-M firmware and linux64.

  compare.py closed TARGET.txt HOST.txt [--tol 1e-12]
      the `design` lines (status and message) must be equal, case by case; the `u` and `x`
      lines agree to --tol (absolute); prints how many are bit-identical and the largest
      difference in ulps. Lines only one side has (`embedded ...`, `ticks ...`) are ignored.
  compare.py probe TARGET.txt HOST.txt
      per operation, how many of the results differ and by how many ulps at most; + - * /
      and sqrt must be bit-identical (IEEE 754 rounds them correctly on both platforms).
Exit status 0 when every "must" holds."""
import struct
import sys

def f(bits):
    return struct.unpack("<d", struct.pack("<Q", int(bits, 16)))[0]


def ordered(bits):
    """The double's position on the line of doubles (for ulp distances)."""
    u = int(bits, 16)
    return u if u < 1 << 63 else -(u - (1 << 63))


def ulps(a, b):
    return abs(ordered(a) - ordered(b))


def lines(path, tag):
    out = []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            line = line.rstrip("\n")
            if line.startswith(tag + " "):
                out.append(line[len(tag) + 1:])
    return out


def closed(target, host, tol):
    ok = True
    td = dict(l.split(" ", 1) for l in lines(target, "design"))
    hd = dict(l.split(" ", 1) for l in lines(host, "design"))
    if not td or set(td) != set(hd):
        print(f"FAILED: design cases differ: target {sorted(td)}, host {sorted(hd)}")
        ok = False
    for case in sorted(set(td) & set(hd)):
        if td[case] != hd[case]:
            print(f"FAILED: design {case}:\n  target: {td[case]}\n  host:   {hd[case]}")
            ok = False
    print(f"design cases: {len(td)} on the target, {sum(td.get(c) == hd.get(c) for c in hd)} with the host's status and message")
    tu = [l.split() for l in lines(target, "u")]
    hu = [l.split() for l in lines(host, "u")]
    tx, hx = lines(target, "x"), lines(host, "x")
    if [k for k, _ in tu] != [k for k, _ in hu] or not tu or len(tx) != 1 or len(hx) != 1:
        print("FAILED: the u samples or the final x differ in number")
        return False
    pairs = [(f"u[{k}]", a, b) for (k, a), (_, b) in zip(tu, hu)]
    pairs += [(f"x{i + 1}(10)", a, b) for i, (a, b) in enumerate(zip(tx[0].split(), hx[0].split()))]
    same = sum(a == b for _, a, b in pairs)
    worst = max(pairs, key=lambda p: abs(f(p[1]) - f(p[2])))
    diff = abs(f(worst[1]) - f(worst[2]))
    print(f"values: {len(pairs)} compared, {same} bit-identical; largest difference {diff:.3e} "
          f"({worst[0]}: {f(worst[1])!r} vs {f(worst[2])!r}, {ulps(worst[1], worst[2])} ulp); "
          f"tolerance {tol:.0e}")
    if not diff <= tol:
        print("FAILED: beyond the tolerance")
        ok = False
    return ok


OPS = ["a+b", "a-b", "a*b", "a/b", "sqrt", "sin", "cos", "exp", "log", "log10", "pow", "atan2", "hypot"]
EXACT = {0, 1, 2, 3, 4}


def probe(target, host):
    t = [l.split() for l in lines(target, "p")]
    h = [l.split() for l in lines(host, "p")]
    if len(t) != len(h) or not t or any(a[:3] != b[:3] for a, b in zip(t, h)):
        print(f"FAILED: the cases differ ({len(t)} on the target, {len(h)} on the host)")
        return False
    ok = True
    report = []
    for op, name in enumerate(OPS):
        rows = [(a[3], b[3]) for a, b in zip(t, h) if int(a[0]) == op]
        diff = [ulps(x, y) for x, y in rows if x != y]
        report.append(f"{name} {len(diff)}/{len(rows)}" + (f" (max {max(diff)} ulp)" if diff else ""))
        if op in EXACT and diff:
            print(f"FAILED: {name} is correctly rounded in IEEE 754, yet {len(diff)} results differ")
            ok = False
    print("results that differ from linux64's: " + ", ".join(report))
    return ok


def main():
    args = sys.argv[1:]
    tol = 1e-12
    if "--tol" in args:
        i = args.index("--tol")
        tol = float(args[i + 1])
        del args[i:i + 2]
    if len(args) != 3 or args[0] not in ("closed", "probe"):
        print(__doc__)
        return 2
    ok = closed(args[1], args[2], tol) if args[0] == "closed" else probe(args[1], args[2])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
