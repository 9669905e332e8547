#!/usr/bin/env python3
"""predict_error of `rayshoot table` with a busy neighbour.

Starts one CPU-bound process beside the table (a loop in another process,
as a second user of a shared machine would be), runs `rayshoot table` on a
few scenes with the default RSAs, and prints every row's predict_error, the
worst, and the agreement of T_app by the clock and by eq. 10. Run it twice,
with and without `--quiet`, to set a shared machine beside a quiet one.

    scripts/predict_busy.py [--scenes tetra6 gears4 rings7] [--quiet]
                            [--rayshoot target/release/rayshoot] [-- ARGS]

ARGS after `--` go to `rayshoot table` unchanged. Exits 1 when a row's
predict_error is above the bound (5 % busy, 3 % quiet), so that a script
can tell; the figures are printed either way. It is a benchmark, not a
test: timing is never asserted by `cargo test`.
"""

import argparse
import json
import multiprocessing
import os
import subprocess
import sys
import tempfile
import time


def spin(stop):
    x = 0
    while not stop.is_set():
        for _ in range(100000):
            x = (x * 1103515245 + 12345) & 0xFFFFFFFF


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scenes", nargs="+", default=["tetra6", "gears4", "rings7"])
    p.add_argument("--quiet", action="store_true", help="no neighbour")
    p.add_argument("--rayshoot", default=None, help="the rayshoot binary")
    p.add_argument("rest", nargs=argparse.REMAINDER)
    a = p.parse_args()
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = a.rayshoot or os.path.join(here, "target", "release", "rayshoot")
    if not os.path.exists(exe):
        subprocess.run(
            ["cargo", "build", "--release", "--bin", "rayshoot"], cwd=here, check=True
        )
    rest = a.rest[1:] if a.rest[:1] == ["--"] else a.rest
    bound = 0.03 if a.quiet else 0.05
    stop = multiprocessing.Event()
    neighbour = None
    if not a.quiet:
        neighbour = multiprocessing.Process(target=spin, args=(stop,), daemon=True)
        neighbour.start()
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "table.json")
        cmd = [exe, "table", "--scenes", *a.scenes, "--json", out, "-o", os.path.join(d, "table.md"), *rest]
        started = time.time()
        try:
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        finally:
            if neighbour is not None:
                stop.set()
                neighbour.join(5)
        took = time.time() - started
        doc = json.load(open(out))
    cpu = doc.get("conditions", {}).get("cpu_model") or "?"
    load = os.getloadavg()[0]
    print(f"# rayshoot table --scenes {' '.join(a.scenes)} {' '.join(rest)}")
    print(f"# {'quiet' if a.quiet else 'one busy neighbour process'}; CPU {cpu}; "
          f"load average {load:.2f} at the end; {took:.0f} s")
    print(f"{'scene':<10} {'rsa':<8} {'predict_error':>13} {'clock/eq.10':>11} {'Θ_IT+Θ_TS':>10}  interval")
    worst = 0.0
    for r in doc["rows"]:
        pe = r["predict_error"]
        worst = max(worst, pe) if pe is not None else worst
        ratio = r["t_app_inside"] / r["t_app"] if r["t_app"] else float("nan")
        theta = (r["theta_it"] or 0) + (r["theta_ts"] or 0)
        lo, hi = r["theta_rsa_ci"]
        print(f"{r['scene']:<10} {r['accel']:<8} {pe * 100:>12.2f}% {ratio:>11.3f} {theta:>10.2f}  {lo:.2f}–{hi:.2f}")
    print(f"worst predict_error {worst * 100:.2f} % (bound {bound * 100:.0f} %)")
    return 0 if worst <= bound else 1


if __name__ == "__main__":
    sys.exit(main())
