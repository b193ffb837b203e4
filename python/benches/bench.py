"""Python-side speed, for the book's performance chapter: `quadflat.run` against the CLI's own `wall_s` for
the same run (target: within 15 %), `quadflat.sweep` on 1 and 2 threads (target: 2 at
least 1.8 x 1), and, when a RotorPy venv is given, the peer's circle in the same session.

    ~/.cache/quadflat/venv/bin/python python/benches/bench.py [QUADFLAT_BIN] [PEER_PYTHON]
"""

import json
import os
import statistics
import subprocess
import sys
import time

import quadflat

cli = sys.argv[1] if len(sys.argv) > 1 else "quadflat"
peer = sys.argv[2] if len(sys.argv) > 2 else None
REPEAT = 7


def median(xs):
    return statistics.median(xs)


# 1. One run: the wall time the engine reports inside Python against the CLI's.
py_wall, py_call, cli_wall = [], [], []
for _ in range(REPEAT):
    t0 = time.perf_counter()
    r = quadflat.run("faessler-circle")
    py_call.append(time.perf_counter() - t0)
    py_wall.append(r.summary["wall_s"])
    out = subprocess.run([cli, "run", "faessler-circle"], capture_output=True, text=True)
    cli_wall.append(json.loads(out.stdout)["wall_s"])
steps = r.summary["steps"]
print(f"run faessler-circle ({steps} steps): CLI wall_s {1e3 * median(cli_wall):.1f} ms, "
      f"quadflat.run wall_s {1e3 * median(py_wall):.1f} ms, whole call with arrays {1e3 * median(py_call):.1f} ms "
      f"({median(py_call) / median(cli_wall):.2f} x the CLI's wall_s); {steps / median(py_call) / 1e6:.2f} M steps/s")

# 2. A sweep of 16 variants on 1 and 2 threads.
base = quadflat.Scenario.preset("faessler-circle").set("sim.duration", 10.0)
grid = {"controller.kp[0]": [6, 7, 8, 9, 10, 11, 12, 13], "controller.kp[1]": [9, 10]}
rates = {}
for jobs in (1, 2):
    ts = []
    for _ in range(3):
        t0 = time.perf_counter()
        rows = quadflat.sweep(base, grid, jobs=jobs)
        ts.append(time.perf_counter() - t0)
    n = len(rows)
    per = n / median(ts)
    rates[jobs] = per
    print(f"sweep, {n} variants of 10 s, {jobs} thread(s): {per:.1f} runs/s, "
          f"{per * rows[0]['summary']['steps'] / 1e6:.2f} M steps/s")
print(f"sweep speed-up, 2 threads over 1: {rates[2] / rates[1]:.2f} x")

# 3. The peer, same session.
if peer:
    out = subprocess.run([peer, os.path.join(os.path.dirname(__file__), "peer", "rotorpy_circle.py"), "1000", "5"],
                         capture_output=True, text=True)
    print("peer:", out.stdout.strip() or out.stderr.strip()[-400:])
    c1k = quadflat.Scenario.preset("faessler-circle")
    t0 = time.perf_counter()
    r = quadflat.run(c1k)
    dt = time.perf_counter() - t0
    print(f"quadflat.run faessler-circle: {r.summary['steps'] / dt / 1e6:.2f} M steps/s (4 kHz physics)")
