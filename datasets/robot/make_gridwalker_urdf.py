#!/usr/bin/env python3
"""Writes gridwalker.urdf: the project's HRP-2-class humanoid, from public figures of HRP-2
(Kaneko et al., ICRA 2004): 1.54 m tall, 58 kg, 30 joints (6 per leg, waist pitch and yaw,
neck yaw and pitch, 6 per arm and a one-joint hand), stereo cameras 0.144 m apart in the head.

Frames: every link frame is x forward, y left, z up when all joints are at zero (standing straight,
arms down). Leg: hip yaw (z), roll (x), pitch (y) intersect at the hip; knee (y); ankle pitch (y)
and roll (x) intersect at the ankle, 0.10 m above the sole. Thigh and shank are 0.32 m. Links are
boxes of uniform density (visual = collision = the inertia's box). Standing straight the robot is
1.56 m high; its standard walking posture (knees bent, waist 0.06 m lower) 1.50 m.

Run: python3 make_gridwalker_urdf.py > gridwalker.urdf
"""
import math

links, joints = [], []


def box_inertia(m, sx, sy, sz):
    return (m * (sy * sy + sz * sz) / 12, m * (sx * sx + sz * sz) / 12, m * (sx * sx + sy * sy) / 12)


def link(name, mass, size, center):
    """A link with one box (size, centred at `center` in the link frame)."""
    ixx, iyy, izz = box_inertia(mass, *size)
    c = " ".join("%.4f" % v for v in center)
    s = " ".join("%.4f" % v for v in size)
    links.append(f"""  <link name="{name}">
    <inertial>
      <origin xyz="{c}" rpy="0 0 0"/>
      <mass value="{mass:.3f}"/>
      <inertia ixx="{ixx:.6f}" ixy="0" ixz="0" iyy="{iyy:.6f}" iyz="0" izz="{izz:.6f}"/>
    </inertial>
    <visual><origin xyz="{c}" rpy="0 0 0"/><geometry><box size="{s}"/></geometry></visual>
    <collision><origin xyz="{c}" rpy="0 0 0"/><geometry><box size="{s}"/></geometry></collision>
  </link>""")


def frame(name):
    links.append(f'  <link name="{name}"/>')


def joint(name, kind, parent, child, xyz, axis=None, lower=0.0, upper=0.0, effort=0.0, velocity=0.0, rpy=(0, 0, 0)):
    o = " ".join("%.4f" % v for v in xyz)
    r = " ".join("%.6f" % v for v in rpy)
    text = f'  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    text += f'    <origin xyz="{o}" rpy="{r}"/>\n'
    if axis is not None:
        text += '    <axis xyz="%d %d %d"/>\n' % axis
        text += f'    <limit lower="{lower:.4f}" upper="{upper:.4f}" effort="{effort:.1f}" velocity="{velocity:.1f}"/>\n'
    text += "  </joint>"
    joints.append(text)


X, Y, Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)
deg = math.pi / 180

# Pelvis (the floating base).
link("WAIST", 10.0, (0.20, 0.26, 0.16), (0.0, 0.0, 0.0))

# Trunk: waist yaw, then waist pitch; the chest carries the computers and batteries.
joint("CHEST_Y", "revolute", "WAIST", "CHEST_Y_LINK", (0, 0, 0.10), Z, -60 * deg, 60 * deg, 150, 4)
link("CHEST_Y_LINK", 0.3, (0.06, 0.06, 0.04), (0, 0, 0))
joint("CHEST_P", "revolute", "CHEST_Y_LINK", "CHEST", (0, 0, 0), Y, -5 * deg, 60 * deg, 150, 4)
link("CHEST", 12.0, (0.24, 0.36, 0.36), (-0.01, 0.0, 0.19))

# Head: neck yaw and pitch (positive pitch looks down), two cameras 0.144 m apart.
joint("HEAD_Y", "revolute", "CHEST", "HEAD_Y_LINK", (0, 0, 0.38), Z, -70 * deg, 70 * deg, 20, 4)
link("HEAD_Y_LINK", 0.3, (0.05, 0.05, 0.04), (0, 0, 0))
joint("HEAD_P", "revolute", "HEAD_Y_LINK", "HEAD", (0, 0, 0), Y, -60 * deg, 45 * deg, 20, 4)
link("HEAD", 2.2, (0.20, 0.18, 0.26), (0.01, 0.0, 0.13))
for side, y in (("L", 0.072), ("R", -0.072)):
    joint(f"CAMERA_{side}_JOINT", "fixed", "HEAD", f"CAMERA_{side}", (0.09, y, 0.10))
    frame(f"CAMERA_{side}")
    # The optical frame: z forward, x right, y down (OpenCV).
    joint(f"CAMERA_{side}_OPTICAL_JOINT", "fixed", f"CAMERA_{side}", f"CAMERA_{side}_OPTICAL", (0, 0, 0),
          rpy=(-math.pi / 2, 0, -math.pi / 2))
    frame(f"CAMERA_{side}_OPTICAL")

# Arms: shoulder pitch, roll, yaw; elbow pitch; wrist yaw, pitch; a one-joint gripper.
for side, s in (("L", 1), ("R", -1)):
    a = f"{side}ARM"
    joint(f"{a}_SHOULDER_P", "revolute", "CHEST", f"{a}_LINK1", (0, s * 0.22, 0.32), Y, -180 * deg, 60 * deg, 100, 4)
    link(f"{a}_LINK1", 0.6, (0.08, 0.06, 0.08), (0, 0, 0))
    lo, hi = (-10 * deg, 100 * deg) if s > 0 else (-100 * deg, 10 * deg)
    joint(f"{a}_SHOULDER_R", "revolute", f"{a}_LINK1", f"{a}_LINK2", (0, 0, 0), X, lo, hi, 100, 4)
    link(f"{a}_LINK2", 0.6, (0.08, 0.08, 0.06), (0, 0, -0.03))
    joint(f"{a}_SHOULDER_Y", "revolute", f"{a}_LINK2", f"{a}_LINK3", (0, 0, 0), Z, -90 * deg, 90 * deg, 60, 4)
    link(f"{a}_LINK3", 1.8, (0.10, 0.10, 0.25), (0, 0, -0.125))
    joint(f"{a}_ELBOW", "revolute", f"{a}_LINK3", f"{a}_LINK4", (0, 0, -0.25), Y, -135 * deg, 2 * deg, 60, 4)
    link(f"{a}_LINK4", 1.3, (0.09, 0.09, 0.22), (0, 0, -0.11))
    joint(f"{a}_WRIST_Y", "revolute", f"{a}_LINK4", f"{a}_LINK5", (0, 0, -0.22), Z, -150 * deg, 150 * deg, 20, 4)
    link(f"{a}_LINK5", 0.3, (0.06, 0.06, 0.03), (0, 0, -0.015))
    joint(f"{a}_WRIST_P", "revolute", f"{a}_LINK5", f"{a}_LINK6", (0, 0, -0.03), Y, -90 * deg, 90 * deg, 20, 4)
    link(f"{a}_LINK6", 0.6, (0.05, 0.09, 0.10), (0, 0, -0.05))
    joint(f"{a}_HAND", "revolute", f"{a}_LINK6", f"{a}_HAND_LINK", (0, 0, -0.10), X, -5 * deg, 60 * deg, 10, 4)
    link(f"{a}_HAND_LINK", 0.2, (0.04, 0.02, 0.06), (0, 0, -0.03))

# Legs: hip yaw, roll, pitch; knee; ankle pitch, roll.
for side, s in (("L", 1), ("R", -1)):
    l = f"{side}LEG"
    joint(f"{l}_HIP_Y", "revolute", "WAIST", f"{l}_LINK1", (0, s * 0.095, -0.08), Z, -45 * deg, 45 * deg, 200, 4)
    link(f"{l}_LINK1", 0.7, (0.08, 0.06, 0.06), (0, 0, 0.02))
    lo, hi = (-30 * deg, 45 * deg) if s > 0 else (-45 * deg, 30 * deg)
    joint(f"{l}_HIP_R", "revolute", f"{l}_LINK1", f"{l}_LINK2", (0, 0, 0), X, lo, hi, 300, 4)
    link(f"{l}_LINK2", 0.8, (0.08, 0.08, 0.08), (0, 0, 0))
    joint(f"{l}_HIP_P", "revolute", f"{l}_LINK2", f"{l}_LINK3", (0, 0, 0), Y, -125 * deg, 42 * deg, 300, 4)
    link(f"{l}_LINK3", 4.5, (0.12, 0.11, 0.32), (0, 0, -0.16))
    joint(f"{l}_KNEE", "revolute", f"{l}_LINK3", f"{l}_LINK4", (0, 0, -0.32), Y, 0 * deg, 150 * deg, 300, 4)
    link(f"{l}_LINK4", 2.8, (0.11, 0.10, 0.32), (0, 0, -0.16))
    joint(f"{l}_ANKLE_P", "revolute", f"{l}_LINK4", f"{l}_LINK5", (0, 0, -0.32), Y, -75 * deg, 42 * deg, 200, 4)
    link(f"{l}_LINK5", 0.6, (0.07, 0.07, 0.06), (0, 0, 0))
    lo, hi = -35 * deg, 35 * deg
    joint(f"{l}_ANKLE_R", "revolute", f"{l}_LINK5", f"{l}_FOOT", (0, 0, 0), X, lo, hi, 200, 4)
    link(f"{l}_FOOT", 1.8, (0.23, 0.14, 0.04), (0.0, 0.0, -0.08))
    joint(f"{l}_SOLE_JOINT", "fixed", f"{l}_FOOT", f"{l}_SOLE", (0, 0, -0.10))
    frame(f"{l}_SOLE")

print('<?xml version="1.0"?>')
print("<!-- Generated by make_gridwalker_urdf.py: the gridwalk project's HRP-2-class humanoid. -->")
print('<robot name="gridwalker">')
print("\n".join(links))
print("\n".join(joints))
print("</robot>")
