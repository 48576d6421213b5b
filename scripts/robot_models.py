#!/usr/bin/env python3
"""Writes assets/robots/{yam,arx_x5}/{*.urdf,arm.mjcf} from the figures in shared/robots/README.md,
and assets/robots/kino/{kino.urdf,arm.mjcf,body.mjcf} from our own figures below.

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


# ---------------------------------------------------------------------------------------------
# MJCF arm templates for the simulator (assets/robots/<name>/arm.mjcf). The scene builder
# replaces {arm}, {pos} and {quat} and puts each "gptpolicy:<section>" block into that section.

def mj(v):
    return " ".join("%.12g" % c for c in v)


def mj_capsule(radius, half, pos, along_x, rgba):
    axis = ' zaxis="1 0 0"' if along_x else ""
    return ('<geom type="capsule" size="%g %g" pos="%s"%s rgba="%s"/>'
            % (radius, half, mj(pos), axis, rgba))


def mjcf_yam():
    rgba = ["0.2 0.2 0.22 1", "0.85 0.85 0.88 1", "0.2 0.2 0.22 1", "0.85 0.85 0.88 1",
            "0.2 0.2 0.22 1", "0.85 0.85 0.88 1"]
    bodies = [  # name, pos, quat, range, mass, inertia, com, kp, damping, armature, force
        ("link_1", (0, 0, 0.0631), (1, 0, 0, 1), (-2.61799, 3.05433), 0.12415,
         (1.80751e-4, 1.45532e-4, 5.89179e-5), (-0.00192861, -0.00795735, 0.0208176), 40, 2.5, 0.032, 28),
        ("link_2", (2.5e-5, -0.02, 0.0409), (1, 1, 1, 1), (0, 3.66519), 1.24434,
         (0.0121902, 0.0121318, 6.83304e-4), (0.132008, 2.1e-6, 0.000293073), 40, 2.5, 0.032, 28),
        ("link_3", (0.264, 0, 0), (0, 1, 0, 0), (0, 3.66519), 0.853698,
         (0.00699732, 0.00696112, 7.88244e-4), (-0.121816, -0.054846, -0.000111108), 40, 2.5, 0.032, 28),
        ("link_4", (-0.245, -0.06, 0), (1, 0, 0, 0), (-1.5708, 1.5708), 0.463511,
         (7.91532e-4, 7.44733e-4, 2.82116e-4), (-0.0769778, -0.0527104, 0.000154878), 20, 0.5, 0.0018, 10),
        ("link_5", (-0.074, -0.0395, 2.5e-5), (1, -1, 1, 1), (-1.5708, 1.5708), 0.350962,
         (1.97802e-4, 1.775e-4, 1.47402e-4), (3.64861e-5, 0.00025665, 0.0353526), 10, 1.0, 0.0018, 10),
        ("link_6", (0, 0.0353, 0.0395), (1, -1, 0, 0), (-2.0944, 2.0944), 0.367476,
         (2.65958e-4, 2.42686e-4, 2.27409e-4), (-0.000217767, 7.37059e-5, 0.0270545), 10, 1.0, 0.0018, 10),
    ]
    caps = {
        "link_2": [(0.032, 0.11, (0.13, 0, 0), True), (0.033, 0.02, (0, 0, 0), False),
                   (0.033, 0.025, (0.265, 0, 0), False)],
        "link_3": [(0.034, 0.12, (-0.14, -0.06, 0), True), (0.034, 0.015, (-0.24, -0.06, 0), False)],
        "link_4": [(0.03, 0.015, (-0.073, -0.06, 0), False)],
        "link_5": [(0.03, 0.015, (0, 0.025, 0.0395), False)],
        "link_6": [(0.03, 0.005, (0, 0, 0.03), False)],
    }
    wb = ['<body name="{arm}_base" pos="{pos}" quat="{quat}">',
          mj_capsule(0.033, 0.01, (0, 0, 0.026), False, "0.2 0.2 0.22 1")]
    act, excl = [], []
    parent = "{arm}_base"
    for i, (name, pos, quat, rng, mass, inertia, com, kp, damp, arm, force) in enumerate(bodies):
        body = "{arm}_" + name
        wb.append('<body name="%s" pos="%s" quat="%s">' % (body, mj(pos), mj(quat)))
        wb.append('<inertial pos="%s" mass="%g" diaginertia="%s"/>' % (mj(com), mass, mj(inertia)))
        wb.append('<joint name="{arm}_joint%d" axis="0 0 1" range="%.9g %.9g" damping="%g" '
                  'armature="%g" frictionloss="0.1"/>' % (i + 1, rng[0], rng[1], damp, arm))
        for c in caps.get(name, ()):
            wb.append(mj_capsule(*c, rgba[i]))
        act.append('<position name="{arm}_joint%d" joint="{arm}_joint%d" kp="%g" ctrlrange="%.9g %.9g" '
                   'forcerange="%g %g"/>' % (i + 1, i + 1, kp, rng[0], rng[1], -force, force))
        excl.append('<exclude body1="%s" body2="%s"/>' % (parent, body))
        parent = body
    # Hand (link_6): TCP and flange sites, wrist camera, two slide fingers mirrored by equality.
    wb.append('<site name="{arm}_tcp" pos="0 0 0.1347" quat="1 0 0 -1" size="0.004" group="4" rgba="1 0 0 0.5"/>')
    wb.append('<site name="{arm}_flange" pos="0 0 0" quat="1 0 0 -1" size="0.004" group="4" rgba="0 0 1 0.5"/>')
    wb.append('<geom type="box" size="0.045 0.018 0.012" pos="0 0 0.05" rgba="0.2 0.2 0.22 1"/>')
    wb.append('<camera name="{arm}_wrist" pos="0 -0.06 0.03" xyaxes="1 0 0 0 -0.86 0.51" fovy="58"/>')
    for f, sign in (("a", 1), ("b", -1)):
        wb.append('<body name="{arm}_finger_%s">' % f)
        wb.append('<joint name="{arm}_finger_%s" type="slide" axis="%d 0 0" range="0 0.0375" '
                  'damping="10" armature="0.1"/>' % (f, sign))
        wb.append('<inertial pos="%g 0 0.1" mass="0.118" diaginertia="3e-5 3e-5 1e-5"/>' % (0.01 * sign))
        wb.append('<geom type="box" size="0.003 0.008 0.03" pos="%g 0 0.09" rgba="0.3 0.3 0.32 1" '
                  'contype="0" conaffinity="0"/>' % (0.011 * sign))
        wb.append('<geom name="{arm}_pad_%s" type="box" size="0.004 0.012 0.02" pos="%g 0 0.1347" '
                  'rgba="0.95 0.5 0.1 1" friction="1.5 0.02 0.002" condim="4"/>' % (f, 0.004 * sign))
        wb.append('</body>')
        excl.append('<exclude body1="{arm}_link_6" body2="{arm}_finger_%s"/>' % f)
    excl.append('<exclude body1="{arm}_finger_a" body2="{arm}_finger_b"/>')
    chain = ["{arm}_base"] + ["{arm}_" + b[0] for b in bodies]
    # Links two apart overlap near the joints with these capsules; the safety room checks them.
    excl += ['<exclude body1="%s" body2="%s"/>' % (chain[i], chain[i + 2]) for i in range(len(chain) - 2)]
    wb.append('</body>' * 6)
    wb.append('</body>')
    act.append('<position name="{arm}_gripper" joint="{arm}_finger_a" kp="100" ctrlrange="0 0.0375" '
               'forcerange="-10 10"/>')
    eq = ['<joint joint1="{arm}_finger_b" joint2="{arm}_finger_a" polycoef="0 1 0 0 0"/>']
    return wb, act, eq, excl


def mjcf_arx():
    s = 3.67321e-6
    bodies = [  # name, pos, quat, axis, range, mass, inertia, com, kp, damping
        ("link1", (0, 0, 0.0565), (1, 0, 0, 0), (0, 0, 1), (-3.14, 3.14), 0.096804,
         (1.18945e-4, 9.40205e-5, 4.70346e-5), (0.0050395, -0.0077407, 0.020897), 80, 5),
        ("link2", (0.02, 0, 0.047), (1, 0, 0, 0), (0, 1, 0), (0, 3.14), 1.1988,
         (0.0164704, 0.01646, 6.49595e-4), (-0.12992, -0.0011822, -2.6366e-5), 80, 5),
        ("link3", (-0.264, 0, 0), (-s, -1, 0, 0), (0, 1, 0), (0, 3.14), 0.84082,
         (0.0084909, 0.00841207, 7.47034e-4), (0.16181, 0.0011723, -0.05455), 80, 5),
        ("link4", (0.245, -5e-5, -0.06), (1, 0, 0, 0), (0, 1, 0), (-1.7, 1.7), 0.12432,
         (3.03193e-4, 2.35316e-4, 1.01491e-4), (0.041751, 0.0054236, -0.03337), 40, 5),
        ("link5", (0.073914, 5e-5, -0.083391), (1, 0, 0, 0), (0, 0, 1), (-1.7, 1.7), 0.63601,
         (8.48329e-4, 8.2e-4, 2.51671e-4), (-8.3435e-5, -1.5428e-5, 0.052216), 10, 1.5),
        ("link6", (0.025286, 0, 0.083391), (-s, 1, 0, 0), (1, 0, 0), (-3.14, 3.14), 0.44089,
         (5e-4, 3.8e-4, 2.8e-4), (0.041697, 2.4368e-5, 0.00014464), 10, 1.5),
    ]
    caps = {"link1": [(0.035, 0.02, (0, 0, 0.025), False)],
            "link2": [(0.032, 0.12, (-0.132, 0, 0), True)],
            "link3": [(0.03, 0.11, (0.13, 0, -0.055), True)],
            "link4": [(0.03, 0.03, (0.05, 0, -0.04), False)],
            "link5": [(0.03, 0.03, (0, 0, 0.05), False)],
            "link6": [(0.03, 0.04, (0.04, 0, 0), True)]}
    colours = ["0.15 0.15 0.17 1", "0.75 0.1 0.1 1", "0.15 0.15 0.17 1", "0.75 0.1 0.1 1",
               "0.15 0.15 0.17 1", "0.75 0.1 0.1 1"]
    wb = ['<body name="{arm}_base" pos="{pos}" quat="{quat}">',
          mj_capsule(0.04, 0.02, (0, 0, 0.03), False, "0.15 0.15 0.17 1")]
    act, excl = [], []
    parent = "{arm}_base"
    for i, (name, pos, quat, axis, rng, mass, inertia, com, kp, damp) in enumerate(bodies):
        body = "{arm}_" + name
        wb.append('<body name="%s" pos="%s" quat="%s">' % (body, mj(pos), mj(quat)))
        wb.append('<inertial pos="%s" mass="%g" diaginertia="%s"/>' % (mj(com), mass, mj(inertia)))
        wb.append('<joint name="{arm}_joint%d" axis="%s" range="%.9g %.9g" damping="%g" '
                  'armature="0.005" frictionloss="0.3"/>' % (i + 1, mj(axis), rng[0], rng[1], damp))
        for c in caps.get(name, ()):
            wb.append(mj_capsule(*c, colours[i]))
        act.append('<position name="{arm}_joint%d" joint="{arm}_joint%d" kp="%g" ctrlrange="%.9g %.9g" '
                   'forcerange="-100 100"/>' % (i + 1, i + 1, kp, rng[0], rng[1]))
        excl.append('<exclude body1="%s" body2="%s"/>' % (parent, body))
        parent = body
    c = math.cos(math.pi / 4)
    wb.append('<site name="{arm}_tcp" pos="0.145 0 0" quat="%.12g 0 %.12g 0" size="0.004" group="4" rgba="1 0 0 0.5"/>' % (c, c))
    wb.append('<site name="{arm}_flange" pos="0 0 0" size="0.004" group="4" rgba="0 0 1 0.5"/>')
    wb.append('<camera name="{arm}_wrist" pos="0.0475 0 0.075" euler="0 -1.1 -1.5708" fovy="58"/>')
    for f, y, sign in (("a", 0.024896, 1), ("b", -0.0249, -1)):
        wb.append('<body name="{arm}_finger_%s" pos="0.08657 %g -0.0002436">' % (f, y))
        wb.append('<joint name="{arm}_finger_%s" type="slide" axis="0 %d 0" range="0 0.044" '
                  'damping="5" armature="0.01"/>' % (f, sign))
        wb.append('<inertial pos="0.03 0 0" mass="0.0648" diaginertia="1e-5 1e-5 1e-5"/>')
        wb.append('<geom name="{arm}_pad_%s" type="box" size="0.02 0.002 0.00525" pos="0.05 %g 0" '
                  'rgba="0.95 0.5 0.1 1" friction="1.5 0.02 0.002" condim="4"/>' % (f, -0.023 * sign))
        wb.append('<geom type="box" size="0.015 0.002 0.018" pos="0.015 %g 0" rgba="0.3 0.3 0.32 1"/>'
                  % (-0.023 * sign))
        wb.append('</body>')
        excl.append('<exclude body1="{arm}_link6" body2="{arm}_finger_%s"/>' % f)
    excl.append('<exclude body1="{arm}_finger_a" body2="{arm}_finger_b"/>')
    chain = ["{arm}_base"] + ["{arm}_" + b[0] for b in bodies]
    excl += ['<exclude body1="%s" body2="%s"/>' % (chain[i], chain[i + 2]) for i in range(len(chain) - 2)]
    wb.append('</body>' * 6)
    wb.append('</body>')
    act.append('<position name="{arm}_gripper" joint="{arm}_finger_a" kp="40" ctrlrange="0 0.044" '
               'forcerange="-10 10"/>')
    eq = ['<joint joint1="{arm}_finger_b" joint2="{arm}_finger_a" polycoef="0 1 0 0 0"/>']
    return wb, act, eq, excl


def write_mjcf(name, parts):
    wb, act, eq, excl = parts
    path = os.path.join("assets", "robots", name, "arm.mjcf")
    with open(path, "w") as fh:
        fh.write("<!-- %s arm for the MuJoCo scene builder, written by scripts/robot_models.py. -->\n" % name)
        for section, lines in (("worldbody", wb), ("actuator", act), ("equality", eq),
                               ("contact", excl)):
            fh.write("<!-- gptpolicy:%s -->\n" % section)
            fh.write("\n".join(lines) + "\n")
    print("wrote", path)



# ---------------------------------------------------------------------------------------------
# Morphi Kino (issue 14): our own model of the paper's mobile robot. The paper gives only its
# structure (planar base, waist, head pan/tilt, two 7-joint arms, head/chest/wrist cameras); the
# dimensions below are ours, chosen for a table at 0.75 m. One source for URDF and MJCF.

KINO_ARM = [  # link, pos in parent, axis, range, mass, kp, damping
    # Ranges are centred near a posture for reaching over a table (upper arm down and forward,
    # forearm level, wrist down) so that IK's null-space pull towards mid-range keeps to it.
    ("arm01_link", (0.0, 0.0, 0.0), (0, 1, 0), (-1.0, 2.6), 1.2, 300, 30),     # shoulder pitch
    ("arm02_link", (0.06, 0.0, 0.0), (0, 0, 1), (-1.6, 1.6), 1.0, 250, 25),    # shoulder yaw
    ("arm03_link", (0.06, 0.0, 0.0), (1, 0, 0), (-2.8, 2.8), 1.0, 150, 15),    # upper-arm roll
    ("arm04_link", (0.30, 0.0, 0.0), (0, 1, 0), (-2.6, 0.05), 0.8, 150, 15),   # elbow
    ("arm05_link", (0.15, 0.0, 0.0), (1, 0, 0), (-2.8, 2.8), 0.6, 60, 6),      # forearm roll
    ("arm06_link", (0.15, 0.0, 0.0), (0, 1, 0), (-0.6, 2.6), 0.4, 60, 6),      # wrist pitch
    ("arm07_link", (0.05, 0.0, 0.0), (1, 0, 0), (-2.8, 2.8), 0.4, 40, 4),      # wrist roll
]
KINO_TCP = 0.16           # arm08_link (the paper's TCP reference) along arm07 +X
KINO_URDF_VELOCITY = 1.5  # rad/s per arm joint; planning caps it at 0.2 (configs/robots/kino.json)
KINO_CAPS = {  # per link: radius, half length, centre (all along the link's X)
    "arm01_link": (0.05, 0.03, (0.03, 0, 0)), "arm02_link": (0.045, 0.03, (0.03, 0, 0)),
    "arm03_link": (0.04, 0.14, (0.16, 0, 0)), "arm04_link": (0.036, 0.065, (0.085, 0, 0)),
    "arm05_link": (0.033, 0.065, (0.085, 0, 0)), "arm06_link": (0.03, 0.02, (0.025, 0, 0)),
    "arm07_link": (0.035, 0.03, (0.05, 0, 0)),
}
KINO_BASE_HALF = (0.26, 0.23, 0.13)  # base shell box, centre 0.18 m above the floor
KINO_WAIST_Z = 0.42                  # waist pitch axis above the floor
KINO_SHOULDER = (0.03, 0.22, 0.68)   # arm mount in the torso frame (y mirrored for the right arm)
KINO_NECK_Z = 0.90                   # head pan axis in the torso frame
KINO_TILT_Z = 0.07                   # head tilt axis above the pan axis
KINO_HEAD_CAM = (0.09, 0.0, 0.03)    # head camera in the head frame, looking along +X
KINO_CHEST_CAM = (0.11, 0.0, 0.5)    # chest camera in the torso frame, 0.35 rad down
KINO_CHEST_PITCH = 0.35
KINO_WRIST_CAM = (0.06, 0.0, 0.06)   # wrist camera in arm07, 0.45 rad down towards the fingers
KINO_WRIST_PITCH = 0.45
KINO_FINGER = (0.125, 0.046)         # finger body origin (x, travel) in arm07; slide along Y


def kino_urdf():
    out = ['<?xml version="1.0"?>',
           '<!-- Morphi Kino (our model), written by scripts/robot_models.py; docs/robots/kino.md. -->',
           '<!-- Arm velocity limits are nominal; planning uses min(0.2, URDF) (configs/robots/kino.json). -->',
           '<robot name="kino">']
    out += link("world") + link("base_x_link") + link("base_y_link")
    out += joint("base_x", "world", "base_x_link", (0, 0, 0), (1, 0, 0, 0), kind="prismatic",
                 axis=(1, 0, 0), lo=-20, hi=20, effort=500, velocity=0.3)
    out += joint("base_y", "base_x_link", "base_y_link", (0, 0, 0), (1, 0, 0, 0), kind="prismatic",
                 axis=(0, 1, 0), lo=-20, hi=20, effort=500, velocity=0.3)
    hx, hy, hz = KINO_BASE_HALF
    out += ['  <link name="base_link">',
            '    <collision><origin xyz="0 0 0.18"/><geometry><box size="%g %g %g"/></geometry></collision>'
            % (2 * hx, 2 * hy, 2 * hz), '  </link>']
    out += joint("base_yaw", "base_y_link", "base_link", (0, 0, 0), (1, 0, 0, 0), kind="continuous",
                 axis=(0, 0, 1), lo=-math.pi, hi=math.pi, effort=500, velocity=1.0)
    out += ['  <link name="torso_link">',
            '    <collision><origin xyz="0 0 0.38"/><geometry><box size="0.2 0.3 0.64"/></geometry></collision>',
            '  </link>']
    out += joint("waist", "base_link", "torso_link", (0, 0, KINO_WAIST_Z), (1, 0, 0, 0), axis=(0, 1, 0),
                 lo=-0.1, hi=0.6, effort=300, velocity=0.5)
    out += link("head_pan_link") + link("head_link")
    out += joint("head_pan", "torso_link", "head_pan_link", (0, 0, KINO_NECK_Z), (1, 0, 0, 0),
                 axis=(0, 0, 1), lo=-1.2, hi=1.2, effort=20, velocity=1.0)
    out += joint("head_tilt", "head_pan_link", "head_link", (0, 0, KINO_TILT_Z), (1, 0, 0, 0),
                 axis=(0, 1, 0), lo=-0.35, hi=1.0, effort=20, velocity=1.0)
    # Camera links in REP 103 optical convention would differ; these carry MuJoCo's camera frame
    # (looking along -Z, Y up) so that tests compare them to the MJCF cameras directly.
    out += link("head_camera_link")
    out += joint("head_camera_joint", "head_link", "head_camera_link", KINO_HEAD_CAM,
                 cam_quat(0.0), kind="fixed")
    out += link("chest_camera_link")
    out += joint("chest_camera_joint", "torso_link", "chest_camera_link", KINO_CHEST_CAM,
                 cam_quat(KINO_CHEST_PITCH), kind="fixed")
    for side, prefix, sign in (("left", "L", 1), ("right", "R", -1)):
        sx, sy, sz = KINO_SHOULDER
        out += link(prefix + "arm00_link")
        out += joint(prefix + "arm_mount", "torso_link", prefix + "arm00_link", (sx, sign * sy, sz),
                     (1, 0, 0, 0), kind="fixed")
        parent = prefix + "arm00_link"
        for i, (name, pos, axis, rng, mass, kp, damp) in enumerate(KINO_ARM):
            r, h, c = KINO_CAPS[name]
            out += link(prefix + name, mass, (c[0], 0, 0), (0.2 * mass * r * r, 0.1 * mass * 0.04, 0.1 * mass * 0.04),
                        [(r, h, c, True)])
            out += joint("%sjoint%d" % (prefix, i + 1), parent, prefix + name, pos, (1, 0, 0, 0),
                         axis=axis, lo=rng[0], hi=rng[1], effort=60, velocity=KINO_URDF_VELOCITY)
            parent = prefix + name
        # Tool frame: +Z along arm07 +X (approach), +Y the jaw axis; as the ARX X5's.
        q = math.cos(math.pi / 4)
        out += link(prefix + "arm08_link")
        out += joint(prefix + "tcp_joint", parent, prefix + "arm08_link", (KINO_TCP, 0, 0), (q, 0, q, 0),
                     kind="fixed")
        out += link(prefix + "wrist_camera_link")
        out += joint(prefix + "wrist_camera_joint", parent, prefix + "wrist_camera_link", KINO_WRIST_CAM,
                     cam_quat(KINO_WRIST_PITCH), kind="fixed")
    out.append('</robot>')
    return out


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def cam_quat(pitch_down):
    """MuJoCo camera frame (looks along -Z, Y up) for a view along parent +X, pitched down."""
    # Camera axes in the parent: X = -Y_parent, Y = Z_parent, Z = -X_parent (view along +X).
    base = (0.5, 0.5, -0.5, -0.5)
    pitch = (math.cos(pitch_down / 2), 0.0, math.sin(pitch_down / 2), 0.0)
    return quat_mul(pitch, base)


def mjcf_kino_arm():
    wb = ['<body name="{arm}_base" pos="{pos}" quat="{quat}">']
    act, excl = [], []
    parent = "{arm}_base"
    colours = ["0.9 0.9 0.92 1", "0.25 0.27 0.3 1"]
    for i, (name, pos, axis, rng, mass, kp, damp) in enumerate(KINO_ARM):
        body = "{arm}_" + name
        r, h, c = KINO_CAPS[name]
        wb.append('<body name="%s" pos="%s">' % (body, mj(pos)))
        wb.append('<inertial pos="%s" mass="%g" diaginertia="%s"/>'
                  % (mj((c[0], 0, 0)), mass, mj((0.2 * mass * r * r, 0.1 * mass * 0.04, 0.1 * mass * 0.04))))
        wb.append('<joint name="{arm}_joint%d" axis="%s" range="%.9g %.9g" damping="%g" '
                  'armature="0.02" frictionloss="0.2"/>' % (i + 1, mj(axis), rng[0], rng[1], damp))
        wb.append(mj_capsule(r, h, c, True, colours[i % 2]))
        act.append('<position name="{arm}_joint%d" joint="{arm}_joint%d" kp="%g" ctrlrange="%.9g %.9g" '
                   'forcerange="-80 80"/>' % (i + 1, i + 1, kp, rng[0], rng[1]))
        excl.append('<exclude body1="%s" body2="%s"/>' % (parent, body))
        parent = body
    q = math.cos(math.pi / 4)
    wb.append('<site name="{arm}_tcp" pos="%g 0 0" quat="%.12g 0 %.12g 0" size="0.004" group="4" '
              'rgba="1 0 0 0.5"/>' % (KINO_TCP, q, q))
    wb.append('<site name="{arm}_flange" pos="0 0 0" size="0.004" group="4" rgba="0 0 1 0.5"/>')
    wb.append('<geom type="box" size="0.025 0.05 0.02" pos="0.1 0 0" rgba="0.25 0.27 0.3 1"/>')
    wb.append('<camera name="{arm}_wrist" pos="%s" quat="%s" fovy="62"/>'
              % (mj(KINO_WRIST_CAM), mj(cam_quat(KINO_WRIST_PITCH))))
    fx, travel = KINO_FINGER
    for f, sign in (("a", 1), ("b", -1)):
        wb.append('<body name="{arm}_finger_%s" pos="%g 0 0">' % (f, fx))
        wb.append('<joint name="{arm}_finger_%s" type="slide" axis="0 %d 0" range="0 %g" '
                  'damping="5" armature="0.01"/>' % (f, sign, travel))
        wb.append('<inertial pos="0.03 0 0" mass="0.06" diaginertia="1e-5 1e-5 1e-5"/>')
        wb.append('<geom name="{arm}_pad_%s" type="box" size="0.022 0.004 0.012" pos="0.035 %g 0" '
                  'rgba="0.95 0.5 0.1 1" friction="1.5 0.02 0.002" condim="4"/>' % (f, 0.006 * sign))
        wb.append('<geom type="box" size="0.008 0.004 0.015" pos="0.0 %g 0" rgba="0.3 0.3 0.32 1"/>'
                  % (0.006 * sign))
        wb.append('</body>')
        excl.append('<exclude body1="{arm}_arm07_link" body2="{arm}_finger_%s"/>' % f)
    excl.append('<exclude body1="{arm}_finger_a" body2="{arm}_finger_b"/>')
    chain = ["{arm}_base"] + ["{arm}_" + b[0] for b in KINO_ARM]
    excl += ['<exclude body1="%s" body2="%s"/>' % (chain[i], chain[i + 2]) for i in range(len(chain) - 2)]
    excl.append('<exclude body1="kino_torso" body2="{arm}_arm01_link"/>')
    excl.append('<exclude body1="kino_torso" body2="{arm}_arm02_link"/>')
    wb.append('</body>' * len(KINO_ARM))
    wb.append('</body>')
    # Stiff enough that the contact margin (1 cm) squeezes a held bottle with 3 N per finger.
    act.append('<position name="{arm}_gripper" joint="{arm}_finger_a" kp="300" ctrlrange="0 %g" '
               'forcerange="-20 20"/>' % travel)
    eq = ['<joint joint1="{arm}_finger_b" joint2="{arm}_finger_a" polycoef="0 1 0 0 0"/>']
    return wb, act, eq, excl


def mjcf_kino_body():
    """The mobile body: planar base (two slides and a hinge), waist, head; arms go at the marker."""
    hx, hy, hz = KINO_BASE_HALF
    wb = ['<body name="kino_base" pos="0 0 0">',
          # Servo gains near critical damping for the body's mass (about 75 kg) and inertias, so a
          # move settles within the 1 s the backend waits.
          '<joint name="base_x" type="slide" axis="1 0 0" damping="2400" armature="5"/>',
          '<joint name="base_y" type="slide" axis="0 1 0" damping="2400" armature="5"/>',
          '<joint name="base_yaw" type="hinge" axis="0 0 1" damping="300" armature="2"/>',
          '<inertial pos="0 0 0.15" mass="40" diaginertia="2 2 2"/>',
          '<geom name="kino_base_shell" type="box" size="%g %g %g" pos="0 0 0.18" rgba="0.2 0.21 0.24 1"/>'
          % (hx, hy, hz)]
    for x in (-0.17, 0.17):
        for y in (-0.2, 0.2):
            wb.append('<geom type="cylinder" size="0.05 0.02" pos="%g %g 0.05" zaxis="0 1 0" '
                      'rgba="0.05 0.05 0.05 1" contype="0" conaffinity="0"/>' % (x, y))
    wb += ['<body name="kino_torso" pos="0 0 %g">' % KINO_WAIST_Z,
           '<joint name="waist" type="hinge" axis="0 1 0" range="-0.1 0.6" damping="400" armature="1"/>',
           '<inertial pos="0 0 0.3" mass="15" diaginertia="0.6 0.6 0.3"/>',
           '<geom name="kino_torso_shell" type="box" size="0.1 0.15 0.32" pos="0 0 0.38" rgba="0.9 0.9 0.92 1"/>',
           '<camera name="chest" pos="%s" quat="%s" fovy="58"/>' % (mj(KINO_CHEST_CAM), mj(cam_quat(KINO_CHEST_PITCH))),
           '<geom type="cylinder" size="0.035 %g" pos="0 0 %g" rgba="0.25 0.27 0.3 1" contype="0" conaffinity="0"/>'
           % ((KINO_NECK_Z - 0.7) / 2, (KINO_NECK_Z + 0.7) / 2),
           '<body name="kino_head_pan" pos="0 0 %g">' % KINO_NECK_Z,
           '<joint name="head_pan" type="hinge" axis="0 0 1" range="-1.2 1.2" damping="2" armature="0.05"/>',
           '<inertial pos="0 0 0.02" mass="0.5" diaginertia="0.002 0.002 0.002"/>',
           '<geom type="cylinder" size="0.03 0.035" pos="0 0 0.0" rgba="0.25 0.27 0.3 1" contype="0" conaffinity="0"/>',
           '<body name="kino_head" pos="0 0 %g">' % KINO_TILT_Z,
           '<joint name="head_tilt" type="hinge" axis="0 1 0" range="-0.35 1.0" damping="2" armature="0.05"/>',
           '<inertial pos="0.02 0 0.03" mass="1.2" diaginertia="0.005 0.005 0.005"/>',
           '<geom name="kino_head_shell" type="box" size="0.08 0.1 0.07" pos="0.0 0 0.03" rgba="0.9 0.9 0.92 1"/>',
           '<camera name="head" pos="%s" quat="%s" fovy="55"/>' % (mj(KINO_HEAD_CAM), mj(cam_quat(0.0))),
           '</body>', '</body>',
           '<!-- gptpolicy:arms -->',
           '</body>', '</body>']
    act = ['<position name="base_x" joint="base_x" kp="20000" forcerange="-5000 5000"/>',
           '<position name="base_y" joint="base_y" kp="20000" forcerange="-5000 5000"/>',
           '<position name="base_yaw" joint="base_yaw" kp="5000" forcerange="-2000 2000"/>',
           '<position name="waist" joint="waist" kp="6000" ctrlrange="-0.1 0.6" forcerange="-1200 1200"/>',
           '<position name="head_pan" joint="head_pan" kp="40" ctrlrange="-1.2 1.2" forcerange="-20 20"/>',
           '<position name="head_tilt" joint="head_tilt" kp="40" ctrlrange="-0.35 1.0" forcerange="-20 20"/>']
    excl = ['<exclude body1="kino_base" body2="kino_torso"/>',
            '<exclude body1="kino_torso" body2="kino_head"/>']
    return wb, act, [], excl


def write_sections(path, title, parts):
    wb, act, eq, excl = parts
    with open(path, "w") as fh:
        fh.write("<!-- %s, written by scripts/robot_models.py. -->\n" % title)
        for section, lines in (("worldbody", wb), ("actuator", act), ("equality", eq),
                               ("contact", excl)):
            if lines:
                fh.write("<!-- gptpolicy:%s -->\n" % section)
                fh.write("\n".join(lines) + "\n")
    print("wrote", path)


if __name__ == "__main__":
    for name, lines in (("yam", yam()), ("arx_x5", arx())):
        path = os.path.join("assets", "robots", name, name + ".urdf")
        with open(path, "w") as fh:
            fh.write("\n".join(lines) + "\n")
        print("wrote", path)
    write_mjcf("yam", mjcf_yam())
    write_mjcf("arx_x5", mjcf_arx())
    os.makedirs(os.path.join("assets", "robots", "kino"), exist_ok=True)
    with open(os.path.join("assets", "robots", "kino", "kino.urdf"), "w") as fh:
        fh.write("\n".join(kino_urdf()) + "\n")
    print("wrote assets/robots/kino/kino.urdf")
    write_sections(os.path.join("assets", "robots", "kino", "arm.mjcf"), "kino arm for the MuJoCo scene builder", mjcf_kino_arm())
    write_sections(os.path.join("assets", "robots", "kino", "body.mjcf"), "kino mobile body (base, waist, head) for the scene builder", mjcf_kino_body())
