#!/usr/bin/env python3
"""A stand-in for an arm sidecar (the protocol of scripts/hardware/i2rt_arm.py), for tests: each
joint follows its command as a first-order lag (time constant --lag seconds) in wall time."""
import argparse
import json
import sys
import time

parser = argparse.ArgumentParser()
parser.add_argument("--home", default="0,1.047,1.047,0,0,0")
parser.add_argument("--lag", type=float, default=0.03)
parser.add_argument("--die-after", type=int, default=0, help="exit after this many requests")
args = parser.parse_args()
q = [float(x) for x in args.home.split(",")]
target = list(q)
grip, grip_target = 1.0, 1.0
last = time.monotonic()
requests = 0


def advance():
    global last, grip
    now = time.monotonic()
    a = min(1.0, (now - last) / args.lag)
    last = now
    dq = []
    for i in range(len(q)):
        step = (target[i] - q[i]) * a
        q[i] += step
        dq.append(step / max(now - last + 1e-3, 1e-3))
    grip += (grip_target - grip) * a
    return dq


for line in sys.stdin:
    requests += 1
    if args.die_after and requests > args.die_after:
        sys.exit(3)
    req = json.loads(line)
    dq = advance()
    if req["op"] == "read":
        out = {"q": q, "dq": [0.0] * len(q), "tau": [0.1] * len(q), "gripper": grip}
    else:
        target = [float(x) for x in req["q"]]
        grip_target = float(req["gripper"])
        out = {"ok": True}
    sys.stdout.write(json.dumps(out) + "\n")
    sys.stdout.flush()
