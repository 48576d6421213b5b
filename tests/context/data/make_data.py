#!/usr/bin/env python3
"""Writes the fixed demonstrations of the context tests (tiny PNGs, demo.json, an action log).

Run from this folder: python3 make_data.py. The output is committed; rerun only to change it.
"""
import json, math, os, struct, zlib


def png(path, w, h, rgb_of):
    raw = b"".join(b"\0" + b"".join(bytes(rgb_of(x, y)) for x in range(w)) for y in range(h))
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)
    data = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "wb") as f:
        f.write(data)


def frame(path, seed):
    png(path, 32, 24, lambda x, y: ((x * 8 + seed * 40) % 256, (y * 10 + seed * 70) % 256, (seed * 90) % 256))


# Human demonstration: one view, three keyframes.
human = {"schema_version": 1, "title": "Fold the towel", "source": "human",
         "demonstrator": "one person, third-person view", "coverage": "full task",
         "summary": "The towel is folded in half from left to right.", "outcome": "Folded towel.",
         "cameras": ["top"], "keyframes": []}
for i, t in enumerate([0.0, 2.1, 5.867]):
    frame(f"human_demo/frames/{i:02d}_top.png", i)
    human["keyframes"].append({"t_s": t, "stage": ["start", "grasp edge", "folded"][i],
                               "observation": "", "result": "",
                               "images": {"top": f"frames/{i:02d}_top.png"}})
with open("human_demo/demo.json", "w") as f:
    json.dump(human, f, indent=2)

# Robot demonstration: top and left wrist views, three keyframes; the action log beside it.
robot = {"schema_version": 1, "title": "Move the cube", "source": "robot",
         "demonstrator": "teleoperation", "coverage": "grasp, transport and release",
         "summary": "The left arm grasps the cube and carries it to the right; the right arm stays clear.",
         "outcome": "The cube rests at the target.",
         "coordinate_frame": "each arm's own base frame: +x forward, +y left, +z up; TCP at the calibrated grasp point; quaternions x, y, z, w",
         "source_robot": "yam", "cameras": ["top", "left_wrist"], "keyframes": []}
times = [0.0, 2.5, 6.0]
stages = [("initial cube", "The cube sits on the table; both grippers are open and clear.", "Initial layout."),
          ("left grasp", "The left gripper is closed around the cube.", "The cube is held by the left gripper."),
          ("placed", "The cube stands at the target and the left gripper is open above it.", "The cube is placed.")]
for i, t in enumerate(times):
    frame(f"robot_demo/frames/{i:02d}_top.png", 10 + i)
    frame(f"robot_demo/frames/{i:02d}_left_wrist.png", 20 + i)
    robot["keyframes"].append({
        "t_s": t, "stage": stages[i][0], "observation": stages[i][1], "result": stages[i][2],
        "roles": {"left": "grasps and carries the cube", "right": "stays clear"},
        "images": {"top": f"frames/{i:02d}_top.png", "left_wrist": f"frames/{i:02d}_left_wrist.png"},
        "image_times_s": {"top": round(t + 0.02, 6), "left_wrist": round(t + 0.03, 6)}})
with open("robot_demo/demo.json", "w") as f:
    json.dump(robot, f, indent=2)

# 10 Hz from recording time 100.0 (video t = 0) to 106.5. The left target moves +x at 0.04 m/s,
# its gripper command closes at t = 1.5 and opens at t = 5.5; the right arm holds still and its
# measured gripper drops out from t = 4.0 to 4.2.
rows = []
for k in range(66):
    t = round(k * 0.1, 6)
    x = 0.25 + 0.04 * min(t, 5.0)
    grip = 0.0 if 1.5 <= t < 5.5 else 1.0
    left = {"joint_measured_rad": [round(0.1 + 0.01 * t, 6), -0.2, 0.3, -0.4, 0.5, round(-0.6 + 0.005 * t, 6)],
            "joint_target_rad": [round(0.1 + 0.011 * t, 6), -0.2, 0.3, -0.4, 0.5, round(-0.6 + 0.005 * t, 6)],
            "eef_measured_xyz_xyzw": [round(x - 0.001, 6), 0.1, 0.12, 0.0, 1.0, 0.0, 0.0],
            "eef_target_xyz_xyzw": [round(x, 6), 0.1, 0.12, 0.0, 1.0, 0.0, 0.0],
            "gripper_command": grip, "gripper_measured": round(0.05 + 0.9 * grip, 6)}
    right = {"joint_measured_rad": [-0.1, -0.2, 0.3, -0.4, 0.5, 0.6],
             "joint_target_rad": [-0.1, -0.2, 0.3, -0.4, 0.5, 0.6],
             "eef_measured_xyz_xyzw": [0.2, -0.1, 0.15, 0.0, 1.0, 0.0, 0.0],
             "eef_target_xyz_xyzw": [0.2, -0.1, 0.15, 0.0, 1.0, 0.0, 0.0],
             "gripper_command": 1.0, "gripper_measured": 0.998765}
    if 4.0 <= t <= 4.2 + 1e-9:
        right["gripper_measured"] = None
    rows.append({"t_s": round(100.0 + t, 6), "control_sample_index": k, "left": left, "right": right})
with open("robot_demo/actions.jsonl", "w") as f:
    for r in rows:
        f.write(json.dumps(r) + "\n")
