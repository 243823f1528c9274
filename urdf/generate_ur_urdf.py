#!/usr/bin/env python3
"""Writes urdf/ur10e.urdf and urdf/ur5.urdf from the DH tables, masses and limits of
shared/reference/facts.md (Universal_Robots_ROS2_Description values).

Convention: the root `base_link` is DH frame 0 and `wrist_3_link` is DH frame 6 (the flange).
Standard DH T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); since Rz and Tz commute, joint i's URDF
origin is Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i) and the joint turns about its own +z:
  shoulder_pan  xyz (0, 0, d1)
  shoulder_lift rpy (pi/2, 0, 0)
  elbow         xyz (a2, 0, 0)
  wrist_1       xyz (a3, 0, d4)
  wrist_2       xyz (0, -d5, 0) rpy (pi/2, 0, 0)      [Rx(pi/2) Tz(d5)]
  wrist_3       xyz (0, d6, 0)  rpy (-pi/2, 0, 0)     [Rx(-pi/2) Tz(d6)]
Geometry is primitives (cylinders) sized like the real arms; inertia is that of a solid cylinder
of the link's mass around its main primitive. Run: python3 urdf/generate_ur_urdf.py
With --ros-industrial it writes the same arms in the layout of UR's ROS description instead
(crates/carina-kinematics/tests/data/*_ros_industrial.urdf; see carina_kinematics::frames).
"""
import math
import os
import sys

PI = math.pi
ARMS = {
    "ur10e": dict(
        dh=dict(d1=0.1807, a2=-0.6127, a3=-0.57155, d4=0.17415, d5=0.11985, d6=0.11655),
        masses=[4.0, 7.369, 13.051, 3.989, 2.1, 1.98, 0.615],
        effort=[330, 330, 150, 54, 54, 54],
        velocity_deg=[120, 120, 180, 180, 180, 180],
        # radii: base, shoulder/elbow housings, upper tube, forearm tube, wrist; tube offsets
        rb=0.095, rh=0.075, rt=0.060, rf=0.050, rw=0.045, shoulder_offset=0.176, elbow_offset=0.137,
    ),
    "ur5": dict(
        dh=dict(d1=0.089159, a2=-0.425, a3=-0.39225, d4=0.10915, d5=0.09465, d6=0.0823),
        masses=[4.0, 3.7, 8.393, 2.33, 1.219, 1.219, 0.1879],
        effort=[150, 150, 150, 28, 28, 28],
        velocity_deg=[180, 180, 180, 180, 180, 180],
        rb=0.075, rh=0.060, rt=0.045, rf=0.040, rw=0.0375, shoulder_offset=0.136, elbow_offset=0.1197,
    ),
}
JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
LINKS = ["base_link", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"]


def f(v):
    """Exact (shortest round-trip) text for joint origins, angles and limits."""
    return repr(float(v)) if v != 0 else "0"


def g(v):
    """Geometry and inertia: 10 significant digits are plenty."""
    return f"{float(v):.10g}" if v != 0 else "0"


def g3(a, b, c):
    return f"{g(a)} {g(b)} {g(c)}"


def v3(a, b, c):
    return f"{f(a)} {f(b)} {f(c)}"


def cyl_inertia(m, r, length, axis):
    """Diagonal inertia of a solid cylinder about its centre, axis 'x', 'y' or 'z'."""
    ax = 0.5 * m * r * r
    perp = m * (3 * r * r + length * length) / 12.0
    return {"x": (ax, perp, perp), "y": (perp, ax, perp), "z": (perp, perp, ax)}[axis]


RPY_FOR_AXIS = {"x": (0, PI / 2, 0), "y": (PI / 2, 0, 0), "z": (0, 0, 0)}


def cylinder(name, xyz, axis, r, length, material):
    rpy = RPY_FOR_AXIS[axis]
    geo = f'<cylinder radius="{g(r)}" length="{g(length)}"/>'
    org = f'<origin xyz="{g3(*xyz)}" rpy="{v3(*rpy)}"/>'
    return (
        f'    <visual name="{name}">\n      {org}\n      <geometry>{geo}</geometry>\n'
        f'      <material name="{material}"/>\n    </visual>\n'
        f'    <collision name="{name}">\n      {org}\n      <geometry>{geo}</geometry>\n    </collision>\n'
    )


def link(name, mass, com, inertia_cyl, shapes):
    ixx, iyy, izz = inertia_cyl
    out = f'  <link name="{name}">\n    <inertial>\n      <origin xyz="{g3(*com)}" rpy="0 0 0"/>\n'
    out += f'      <mass value="{g(mass)}"/>\n'
    out += f'      <inertia ixx="{ixx:.6e}" ixy="0" ixz="0" iyy="{iyy:.6e}" iyz="0" izz="{izz:.6e}"/>\n    </inertial>\n'
    for s in shapes:
        out += cylinder(*s)
    return out + "  </link>\n"


def generate(model, p, ros_industrial=False):
    dh = p["dh"]
    d1, a2, a3, d4, d5, d6 = (dh[k] for k in ["d1", "a2", "a3", "d4", "d5", "d6"])
    m = p["masses"]
    rb, rh, rt, rf, rw = p["rb"], p["rh"], p["rt"], p["rf"], p["rw"]
    so = p["shoulder_offset"]
    fo = so - p["elbow_offset"]
    hb = d1 - rh  # base cylinder height: up to the shoulder housing
    links = []
    # base_link: pedestal cylinder z in [0, hb].
    root = "base_link_inertia" if ros_industrial else "base_link"
    links.append(link(root, m[0], (0, 0, hb / 2), cyl_inertia(m[0], rb, hb, "z"),
                      [("base", (0, 0, hb / 2), "z", rb, hb, "ur_grey")]))
    # shoulder_link (joint-1 frame at height d1): housing around joints 1/2.
    links.append(link("shoulder_link", m[1], (0, 0, 0), cyl_inertia(m[1], rh, 2 * rh, "z"),
                      [("shoulder", (0, 0, 0), "z", rh, 2 * rh, "ur_blue")]))
    # upper_arm_link (joint-2 frame, z = shoulder axis): tube along x at z = shoulder offset,
    # housings at both ends along z.
    sh_len = so + rt - rh
    el_lo, el_hi = fo - rf, so + rt
    links.append(link("upper_arm_link", m[2], (a2 / 2, 0, so), cyl_inertia(m[2], rt, abs(a2), "x"), [
        ("upper_arm_tube", (a2 / 2, 0, so), "x", rt, abs(a2), "ur_grey"),
        ("shoulder_housing", (0, 0, rh + sh_len / 2), "z", rh, sh_len, "ur_blue"),
        ("elbow_housing", (a2, 0, (el_lo + el_hi) / 2), "z", 0.85 * rh, el_hi - el_lo, "ur_blue"),
    ]))
    # forearm_link (joint-3 frame): tube along x at z = shoulder - elbow offset.
    links.append(link("forearm_link", m[3], (a3 / 2, 0, fo), cyl_inertia(m[3], rf, abs(a3), "x"),
                      [("forearm_tube", (a3 / 2, 0, fo), "x", rf, abs(a3), "ur_grey")]))
    # wrist_1_link (joint-4 frame): housing along z reaching back to the forearm tube.
    w1_len = d4 - fo + rw
    w1_c = (fo - d4 + rw) / 2
    links.append(link("wrist_1_link", m[4], (0, 0, w1_c), cyl_inertia(m[4], rw, w1_len, "z"),
                      [("wrist_1_housing", (0, 0, w1_c), "z", rw, w1_len, "ur_blue")]))
    # wrist_2_link (joint-5 frame; joint 4's axis is d5 behind along -z): housing along z.
    w2_len = d5 + rw
    w2_c = (rw - d5) / 2
    links.append(link("wrist_2_link", m[5], (0, 0, w2_c), cyl_inertia(m[5], rw, w2_len, "z"),
                      [("wrist_2_housing", (0, 0, w2_c), "z", rw, w2_len, "ur_blue")]))
    # wrist_3_link (flange, DH frame 6): housing from joint 5's axis (d6 behind) to the flange.
    w3_len = d6 - rw
    links.append(link("wrist_3_link", m[6], (0, 0, -w3_len / 2), cyl_inertia(m[6], 0.85 * rw, w3_len, "z"),
                      [("wrist_3_housing", (0, 0, -w3_len / 2), "z", 0.85 * rw, w3_len, "ur_grey")]))

    origins = [
        ((0, 0, d1), (0, 0, 0)),
        ((0, 0, 0), (PI / 2, 0, 0)),
        ((a2, 0, 0), (0, 0, 0)),
        ((a3, 0, d4), (0, 0, 0)),
        ((0, -d5, 0), (PI / 2, 0, 0)),
        ((0, d6, 0), (-PI / 2, 0, 0)),
    ]
    parents = LINKS[:-1]
    if ros_industrial:
        # As UR's xacro writes them: z = cos(alpha) d (not exactly 0), and wrist_3's
        # rpy (pi/2, pi, pi), the same rotation as Rx(-pi/2).
        origins[4] = ((0, -d5, d5 * math.cos(PI / 2)), (PI / 2, 0, 0))
        origins[5] = ((0, d6, d6 * math.cos(PI / 2)), (PI / 2, PI, PI))
        parents = ["base_link_inertia"] + LINKS[1:-1]
    joints = []
    for i, name in enumerate(JOINTS):
        lim = PI if name == "elbow_joint" else 2 * PI
        vel = math.radians(p["velocity_deg"][i])
        (xyz, rpy) = origins[i]
        joints.append(
            f'  <joint name="{name}" type="revolute">\n'
            f'    <parent link="{parents[i]}"/>\n    <child link="{LINKS[i + 1]}"/>\n'
            f'    <origin xyz="{v3(*xyz)}" rpy="{v3(*rpy)}"/>\n    <axis xyz="0 0 1"/>\n'
            f'    <limit lower="{f(-lim)}" upper="{f(lim)}" effort="{f(p["effort"][i])}" velocity="{f(vel)}"/>\n'
            f'  </joint>\n'
        )
    header = (
        '<?xml version="1.0"?>\n'
        f'<!-- {model.upper()} for Carina, generated by urdf/generate_ur_urdf.py from the DH table\n'
        f'     d1={d1} a2={a2} a3={a3} d4={d4} d5={d5} d6={d6} (m), alpha=[pi/2,0,0,pi/2,-pi/2,0].\n'
        '     base_link = DH frame 0, wrist_3_link = DH frame 6 (flange), tool0 = flange (fixed).\n'
        '     Geometry: primitives only. Masses and limits: Universal_Robots_ROS2_Description. -->\n'
        f'<robot name="{model}">\n'
        '  <material name="ur_grey"><color rgba="0.75 0.75 0.78 1"/></material>\n'
        '  <material name="ur_blue"><color rgba="0.25 0.55 0.80 1"/></material>\n'
    )
    tool0 = (
        '  <link name="tool0"/>\n'
        '  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">\n'
        '    <parent link="wrist_3_link"/>\n    <child link="tool0"/>\n'
        '    <origin xyz="0 0 0" rpy="0 0 0"/>\n  </joint>\n'
    )
    if ros_industrial:
        header = (
            '<?xml version="1.0"?>\n'
            f'<!-- {model.upper()} in the layout of UR\'s ROS description (ROS-Industrial frames),\n'
            '     generated by urdf/generate_ur_urdf.py (its ros-industrial option) from the DH table of\n'
            f'     urdf/{model}.urdf: base_link (REP-103) -> base_link_inertia (Rz(pi)) -> the arm;\n'
            '     base = controller base (Rz(pi) from base_link); wrist_3_link -> flange -> tool0\n'
            '     (tool0 = controller flange). Written for Carina\'s tests, not copied. -->\n'
            f'<robot name="{model}">\n'
            '  <material name="ur_grey"><color rgba="0.75 0.75 0.78 1"/></material>\n'
            '  <material name="ur_blue"><color rgba="0.25 0.55 0.80 1"/></material>\n'
            '  <link name="base_link"/>\n'
        )
        fixed = [
            ("base_link-base_link_inertia", "base_link", "base_link_inertia", (0, 0, PI)),
            ("wrist_3-flange", "wrist_3_link", "flange", (0, -PI / 2, -PI / 2)),
            ("flange-tool0", "flange", "tool0", (PI / 2, 0, PI / 2)),
            ("base_link-base_fixed_joint", "base_link", "base", (0, 0, PI)),
        ]
        tool0 = '  <link name="flange"/>\n  <link name="tool0"/>\n  <link name="base"/>\n'
        for name, parent, child, rpy in fixed:
            tool0 += (
                f'  <joint name="{name}" type="fixed">\n'
                f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
                f'    <origin xyz="0 0 0" rpy="{v3(*rpy)}"/>\n  </joint>\n'
            )
    return header + "".join(links) + "".join(joints) + tool0 + "</robot>\n"


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    if sys.argv[1:2] == ["--ros-industrial"]:
        # The test copies in the vendor's layout (carina-kinematics/tests/data).
        out = os.path.join(here, "..", "crates", "carina-kinematics", "tests", "data")
        os.makedirs(out, exist_ok=True)
        for model, params in ARMS.items():
            with open(os.path.join(out, f"{model}_ros_industrial.urdf"), "w") as fh:
                fh.write(generate(model, params, ros_industrial=True))
    else:
        for model, params in ARMS.items():
            with open(os.path.join(here, f"{model}.urdf"), "w") as fh:
                fh.write(generate(model, params))
