#!/usr/bin/env python3
"""One I2RT YAM arm for gptpolicy's hardware server (docs/hardware.md, "sidecar protocol").

Reads one JSON object per line on stdin and answers one per line on stdout:
  {"op": "read"}                          -> {"q": [6], "dq": [6], "tau": [6], "gripper": x, ...}
  {"op": "command", "q": [6], "gripper": x} -> {"ok": true}
Uses I2RT's public Python SDK (i2rt.robots.get_robot.get_yam_robot). At the end of stdin the arm
holds where it is. Run by `gptpolicy hardware serve --arm left=pipe:python3,scripts/hardware/i2rt_arm.py,--channel,can0`.
"""
import argparse
import json
import sys
from typing import List


def answer(obj: dict) -> None:
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--channel", default="can0", help="SocketCAN interface of this arm")
    parser.add_argument("--arm-joints", type=int, default=6, help="joints before the gripper")
    args = parser.parse_args()
    try:
        from i2rt.robots.get_robot import get_yam_robot  # I2RT's SDK, installed on the robot PC
    except ImportError as e:
        answer({"error": "the I2RT SDK is not installed (pip install i2rt): %s" % e})
        return 1
    robot = get_yam_robot(channel=args.channel)
    n = args.arm_joints
    for line in sys.stdin:
        try:
            req = json.loads(line)
            if req.get("op") == "read":
                # get_joint_pos() is the arm's joints then the gripper (normalized, 0 closed).
                pos = [float(x) for x in robot.get_joint_pos()]
                reading = {"q": pos[:n], "gripper": pos[n] if len(pos) > n else 1.0}
                # Velocities and efforts where the SDK's observation has them; zero otherwise.
                if hasattr(robot, "get_observations"):
                    obs = robot.get_observations()
                    for key, name in (("joint_vel", "dq"), ("joint_eff", "tau")):
                        if key in obs:
                            reading[name] = [float(x) for x in obs[key][:n]]
                answer(reading)
            elif req.get("op") == "command":
                target = [float(x) for x in req["q"]] + [float(req["gripper"])]
                if len(target) != n + 1:
                    answer({"error": "command: q must have %d joints" % n})
                    continue
                robot.command_joint_pos(target)
                answer({"ok": True})
            else:
                answer({"error": "unknown op"})
        except (ValueError, KeyError, TypeError) as e:
            answer({"error": "bad request: %s" % e})
    return 0


if __name__ == "__main__":
    sys.exit(main())
