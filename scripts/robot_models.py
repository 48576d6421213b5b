#!/usr/bin/env python3
"""Writes assets/robots/{yam,arx_x5}/*.urdf from the figures in shared/robots/README.md.

Body frames are given there as MuJoCo pos + quat (w x y z, unnormalized); URDF wants xyz + rpy
(fixed-axis X-Y-Z). Capsules become a cylinder plus two end spheres (URDF has no capsule).
Run from the repository root: python3 scripts/robot_models.py
"""
import math
import os


def rpy(q):
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    r00 = 1 - 2 * (y * y + z * z)
    r10 = 2 * (x * y + w * z)
    r20 = 2 * (x * z - w * y)
    r21 = 2 * (y * z + w * x)
    r22 = 1 - 2 * (x * x + y * y)
    r11 = 1 - 2 * (x * x + z * z)
    r12 = 2 * (y * z - w * x)
    sp = max(-1.0, min(1.0, -r20))
    if abs(sp) > 1 - 1e-12:
        return (math.atan2(-r12, r11), math.copysign(math.pi / 2, sp), 0.0)
    return (math.atan2(r21, r22), math.asin(sp), math.atan2(r10, r00))


def f(v):
    return " ".join("%.12g" % c for c in v)


def capsule(radius, half, pos, along_x):
    """URDF collision elements approximating one capsule."""
    ori = (0.0, math.pi / 2, 0.0) if along_x else (0.0, 0.0, 0.0)
    axis = (1, 0, 0) if along_x else (0, 0, 1)
    out = ['    <collision><origin xyz="%s" rpy="%s"/><geometry><cylinder radius="%g" length="%g"/>'
           '</geometry></collision>' % (f(pos), f(ori), radius, 2 * half)]
    for s in (-1, 1):
        end = tuple(p + s * half * a for p, a in zip(pos, axis))
        out.append('    <collision><origin xyz="%s"/><geometry><sphere radius="%g"/></geometry>'
                   '</collision>' % (f(end), radius))
    return out


def link(name, mass=None, com=None, inertia=None, capsules=(), visual_radius=None):
    out = ['  <link name="%s">' % name]
    if mass is not None:
        out.append('    <inertial><origin xyz="%s"/><mass value="%g"/>'
                   '<inertia ixx="%g" ixy="0" ixz="0" iyy="%g" iyz="0" izz="%g"/></inertial>'
                   % (f(com), mass, inertia[0], inertia[1], inertia[2]))
    for c in capsules:
        out += capsule(*c)
    out.append('  </link>')
    return out


def joint(name, parent, child, pos, quat, kind="revolute", axis=(0, 0, 1), lo=0, hi=0,
          effort=0, velocity=0):
    out = ['  <joint name="%s" type="%s">' % (name, kind),
           '    <parent link="%s"/><child link="%s"/>' % (parent, child),
           '    <origin xyz="%s" rpy="%s"/>' % (f(pos), f(rpy(quat)))]
    if kind != "fixed":
        out.append('    <axis xyz="%s"/>' % f(axis))
        out.append('    <limit lower="%.9g" upper="%.9g" effort="%g" velocity="%g"/>'
                   % (lo, hi, effort, velocity))
    out.append('  </joint>')
    return out


def yam():
    bodies = [  # name, parent, pos, quat, range, mass, diag inertia, com, effort
        ("link_1", "base", (0, 0, 0.0631), (1, 0, 0, 1), (-2.61799, 3.05433), 0.12415,
         (1.80751e-4, 1.45532e-4, 5.89179e-5), (-0.00192861, -0.00795735, 0.0208176), 28),
        ("link_2", "link_1", (2.5e-5, -0.02, 0.0409), (1, 1, 1, 1), (0, 3.66519), 1.24434,
         (0.0121902, 0.0121318, 6.83304e-4), (0.132008, 2.1e-6, 0.000293073), 28),
        ("link_3", "link_2", (0.264, 0, 0), (0, 1, 0, 0), (0, 3.66519), 0.853698,
         (0.00699732, 0.00696112, 7.88244e-4), (-0.121816, -0.054846, -0.000111108), 28),
        ("link_4", "link_3", (-0.245, -0.06, 0), (1, 0, 0, 0), (-1.5708, 1.5708), 0.463511,
         (7.91532e-4, 7.44733e-4, 2.82116e-4), (-0.0769778, -0.0527104, 0.000154878), 10),
        ("link_5", "link_4", (-0.074, -0.0395, 2.5e-5), (1, -1, 1, 1), (-1.5708, 1.5708), 0.350962,
         (1.97802e-4, 1.775e-4, 1.47402e-4), (3.64861e-5, 0.00025665, 0.0353526), 10),
        ("link_6", "link_5", (0, 0.0353, 0.0395), (1, -1, 0, 0), (-2.0944, 2.0944), 0.367476,
         (2.65958e-4, 2.42686e-4, 2.27409e-4), (-0.000217767, 7.37059e-5, 0.0270545), 10),
    ]
    caps = {
        "base": [(0.033, 0.01, (0, 0, 0.026), False)],
        "link_2": [(0.032, 0.11, (0.13, 0, 0), True), (0.033, 0.02, (0, 0, 0), False),
                   (0.033, 0.025, (0.265, 0, 0), False)],
        "link_3": [(0.034, 0.12, (-0.14, -0.06, 0), True), (0.034, 0.015, (-0.24, -0.06, 0), False)],
        "link_4": [(0.03, 0.015, (-0.073, -0.06, 0), False)],
        "link_5": [(0.03, 0.015, (0, 0.025, 0.0395), False)],
        "link_6": [(0.03, 0.005, (0, 0, 0.03), False), (0.01, 0.035, (0, 0.039, 0.052), False),
                   (0.01, 0.035, (0, -0.039, 0.052), False)],
    }
    out = ['<?xml version="1.0"?>',
           '<!-- I2RT YAM arm, written by scripts/robot_models.py from shared/robots/README.md. -->',
           '<!-- Joint velocity limits here are nominal motor figures; planning uses configs/robots. -->',
           '<robot name="yam">']
    out += link("base", capsules=caps["base"])
    for i, (name, parent, pos, quat, rng, mass, inertia, com, effort) in enumerate(bodies):
        out += link(name, mass, com, inertia, caps.get(name, ()))
        out += joint("joint%d" % (i + 1), parent, name, pos, quat, lo=rng[0], hi=rng[1],
                     effort=effort, velocity=3.0)
    out += link("flange")
    out += joint("flange_joint", "link_6", "flange", (0, 0, 0), (1, 0, 0, -1), kind="fixed")
    out += link("tcp")
    out += joint("tcp_joint", "link_6", "tcp", (0, 0, 0.1347), (1, 0, 0, -1), kind="fixed")
    out.append('</robot>')
    return out


def arx():
    s = 3.67321e-6
    bodies = [
        ("link1", "base_link", (0, 0, 0.0565), (1, 0, 0, 0), (0, 0, 1), (-3.14, 3.14), 0.096804,
         (1.18945e-4, 9.40205e-5, 4.70346e-5), (0.0050395, -0.0077407, 0.020897)),
        ("link2", "link1", (0.02, 0, 0.047), (1, 0, 0, 0), (0, 1, 0), (0, 3.14), 1.1988,
         (0.0164704, 0.01646, 6.49595e-4), (-0.12992, -0.0011822, -2.6366e-5)),
        ("link3", "link2", (-0.264, 0, 0), (-s, -1, 0, 0), (0, 1, 0), (0, 3.14), 0.84082,
         (0.0084909, 0.00841207, 7.47034e-4), (0.16181, 0.0011723, -0.05455)),
        ("link4", "link3", (0.245, -5e-5, -0.06), (1, 0, 0, 0), (0, 1, 0), (-1.7, 1.7), 0.12432,
         (3.03193e-4, 2.35316e-4, 1.01491e-4), (0.041751, 0.0054236, -0.03337)),
        ("link5", "link4", (0.073914, 5e-5, -0.083391), (1, 0, 0, 0), (0, 0, 1), (-1.7, 1.7),
         0.63601, (8.48329e-4, 8.2e-4, 2.51671e-4), (-8.3435e-5, -1.5428e-5, 0.052216)),
        ("link6", "link5", (0.025286, 0, 0.083391), (-s, 1, 0, 0), (1, 0, 0), (-3.14, 3.14),
         0.44089, (5e-4, 3.8e-4, 2.8e-4), (0.041697, 2.4368e-5, 0.00014464)),
    ]
    out = ['<?xml version="1.0"?>',
           '<!-- ARX X5 arm (ARX L5 figures), written by scripts/robot_models.py from shared/robots/README.md. -->',
           '<!-- Velocity limits stand for the SDK limits (planning uses 0.25x, configs/robots). Collision capsules are our own approximations: the public figures give only the finger boxes. -->',
           '<robot name="arx_x5">']
    out += link("base_link", capsules=[(0.04, 0.02, (0, 0, 0.03), False)])
    radii = {"link1": [(0.035, 0.02, (0, 0, 0.025), False)],
             "link2": [(0.032, 0.12, (-0.132, 0, 0), True)],
             "link3": [(0.03, 0.11, (0.13, 0, -0.055), True)],
             "link4": [(0.03, 0.03, (0.05, 0, -0.04), False)],
             "link5": [(0.03, 0.03, (0, 0, 0.05), False)],
             "link6": [(0.03, 0.04, (0.04, 0, 0), True), (0.008, 0.03, (0.11, 0.023, 0), True),
                       (0.008, 0.03, (0.11, -0.023, 0), True)]}
    for i, (name, parent, pos, quat, axis, rng, mass, inertia, com) in enumerate(bodies):
        out += link(name, mass, com, inertia, radii.get(name, ()))
        out += joint("joint%d" % (i + 1), parent, name, pos, quat, axis=axis, lo=rng[0],
                     hi=rng[1], effort=100 if i < 3 else 40, velocity=2.4)
    out += link("flange")
    out += joint("flange_joint", "link6", "flange", (0, 0, 0), (1, 0, 0, 0), kind="fixed")
    out += link("tcp")
    # Inner-fingertip midpoint 0.145 m along link6 +X; tool +Z = link6 +X, tool +Y = jaw axis.
    c = math.cos(math.pi / 4)
    out += joint("tcp_joint", "link6", "tcp", (0.145, 0, 0), (c, 0, c, 0), kind="fixed")
    out.append('</robot>')
    return out


if __name__ == "__main__":
    for name, lines in (("yam", yam()), ("arx_x5", arx())):
        path = os.path.join("assets", "robots", name, name + ".urdf")
        with open(path, "w") as fh:
            fh.write("\n".join(lines) + "\n")
        print("wrote", path)
