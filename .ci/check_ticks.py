"""Structural checks of a `bica bench ticks` report for CI.

On noisy 2-core VMs absolute figures swing, so this checks that every loop ticked, no process
died and every ratio was computed; it prints the ratios and never fails on a microsecond figure.
"""
import json
import math
import sys

report = json.load(open(sys.argv[1]))
seconds, period_us = report["seconds"], report["period_us"]
expected = seconds * 1e6 / period_us
problems = []
for side in ("runtime", "baseline"):
    count = report[side]["wake"]["count"]
    if count < 0.5 * expected:
        problems.append(f"{side} loop ticked {count} times, expected about {expected:.0f}")
for t in ("transport_small", "transport_large"):
    if report[t]["count"] < seconds * 30 * 0.5:
        problems.append(f"{t}: only {report[t]['count']} frames received")
if report["load_exit"] != "exited cleanly":
    problems.append(f"load process: {report['load_exit']}")
if report["out_of_order"] != 0:
    problems.append(f"{report['out_of_order']} frames out of order")
for k, v in report["ratio"].items():
    if v is None or not math.isfinite(v):
        problems.append(f"ratio {k} not computed")
print(f"ratios runtime/baseline: {report['ratio']}")
print(f"transport p50 ratio 1.5 MB / 64 B: {report['transport_p50_ratio']:.2f}")
if problems:
    print("FAILED:\n  " + "\n  ".join(problems))
    sys.exit(1)
print("tick-latency run: structure ok")
