#!/usr/bin/env python3
"""Embree's own test suite (`embree_verify`, Debian's embree-tools) on
stock Embree and under the shim's swap mode, family by family.

    scripts/embree_verify_families.py [--so target/release/librsa_embree3.so]
        [--accel bvh] [--isa AVX2] [--timeout 600] [--out FILE.md] [--only WORD]

The tests are those whose names contain one of the words below (triangles,
quads, scenes, geometries, buffers, masks, filters, backface culling,
watertightness, regressions, memory), of one instruction set (the best this
CPU has, unless `--isa`). Each family runs once per side, with
`--flatten --sequential`, so that every test's result and what the shim
said during it can be read. Under the shim `RSA_EMBREE_FORWARD=each` makes
it say when a scene goes to Embree, so each test that passes counts as
native (every scene answered by librsa) or forwarded (some scene went to
Embree).

Prints a Markdown table: per family, the tests, those that pass on stock
Embree, those of them that pass under the shim natively and forwarded,
and those that fail under the shim (named below the table). The exit status
is 1 when a test that passes on stock Embree fails under the shim.
"""

import argparse
import os
import re
import subprocess
import sys

WORDS = ["triangle", "quad", "scene", "geometry", "buffer", "ray_masks",
         "intersection_filter", "backface", "watertight", "regression",
         "memory"]
RESULT = re.compile(r"(\S+) \.\.\.(.*?)\[ ?(PASSED|FAILED)[^\]]*\]", re.S)


def best_isa():
    flags = open("/proc/cpuinfo").read()
    if "avx512f" in flags and "avx512vl" in flags:
        return "AVX512"
    if "avx2" in flags:
        return "AVX2"
    return "SSE2"


def leaves(isa):
    out = subprocess.run(["embree_verify", "--print-tests"], capture_output=True,
                         text=True).stdout
    names = []
    for line in out.splitlines():
        line = line.strip()
        if not line or line.endswith("{") or line == "}":
            continue
        if line.startswith(isa + ".") and any(w in line for w in WORDS):
            names.append(line)
    return names


def family(name):
    """The test's name without the instruction set, up to the build mode
    (`Static...`, `Dynamic...`) or the leaf."""
    parts = name.split(".")
    keep = parts[:2]
    for p in parts[2:-1]:
        if p.startswith(("Static", "Dynamic")):
            break
        keep.append(p)
    return ".".join(keep)


def run(regex, env, timeout):
    try:
        p = subprocess.run(["embree_verify", "--no-colors", "--flatten", "--sequential",
                            "--run", regex], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, errors="replace", env=env,
                           timeout=timeout)
        text, rc = p.stdout, p.returncode
    except subprocess.TimeoutExpired as e:
        text = (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) \
            else (e.stdout or "")
        rc = "timeout"
    results = {}
    for m in RESULT.finditer(text):
        results[m.group(1)] = (m.group(3) == "PASSED", "goes to Embree" in m.group(2))
    return results, rc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--so", default="target/release/librsa_embree3.so")
    ap.add_argument("--accel", default="bvh")
    ap.add_argument("--isa", default=best_isa())
    ap.add_argument("--timeout", type=int, default=600)
    ap.add_argument("--out")
    ap.add_argument("--only", help="run only the families whose names contain this")
    a = ap.parse_args()
    so = os.path.abspath(a.so)
    names = leaves(a.isa)
    fams = {}
    for n in names:
        if a.only is None or a.only in family(n):
            fams.setdefault(family(n), []).append(n)
    stock_env = dict(os.environ)
    for k in list(stock_env):
        if k.startswith("RSA_") or k == "LD_PRELOAD":
            del stock_env[k]
    shim_env = dict(stock_env, LD_PRELOAD=so, RSA_ACCEL=a.accel, RSA_EMBREE_FORWARD="each")
    rows, broken, total = [], [], [0, 0, 0, 0, 0]
    for fam, tests in sorted(fams.items()):
        regex = re.escape(fam) + ("\\..*" if tests != [fam] else "")
        stock, rs = run(regex, stock_env, a.timeout)
        shim, rc = run(regex, shim_env, a.timeout)
        passed = [t for t in tests if stock.get(t, (False,))[0]]
        native = [t for t in passed if shim.get(t, (False, False)) == (True, False)]
        fwd = [t for t in passed if shim.get(t, (False, False)) == (True, True)]
        fail = [t for t in passed if t not in native and t not in fwd]
        broken += [(t, "missing" if t not in shim else "failed", rc) for t in fail]
        row = [len(tests), len(passed), len(native), len(fwd), len(fail)]
        total = [x + y for x, y in zip(total, row)]
        rows.append((fam, row, rs, rc))
        print(f"{fam}: {row}", file=sys.stderr)
    lines = [f"`embree_verify` ({a.isa} tests), stock Embree and `LD_PRELOAD={a.so} "
             f"RSA_ACCEL={a.accel}`", "",
             "| family | tests | pass on stock | shim: native | shim: forwarded | shim: fail |",
             "|---|---:|---:|---:|---:|---:|"]
    for fam, row, rs, rc in rows:
        lines.append(f"| {fam} | " + " | ".join(str(x) for x in row) + " |")
    lines.append("| **all** | " + " | ".join(f"**{x}**" for x in total) + " |")
    if broken:
        lines += ["", "Passing on stock Embree, not under the shim:", ""]
        lines += [f"- {t} ({how}; the run's status {rc})" for t, how, rc in broken]
    text = "\n".join(lines) + "\n"
    if a.out:
        with open(a.out, "w") as f:
            f.write(text)
    print(text)
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
