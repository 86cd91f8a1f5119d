"""Write urdf/iiwa14.urdf: the KUKA LBR iiwa 14 R820 on the D-H chain of Table 1 of the paper."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

# Table 1 of the paper: (d_i [m], alpha_i [deg], limit [deg]); a_i = 0 for all joints.
DH = [(0.360, -90, 170), (0.0, 90, 120), (0.420, -90, 170), (0.0, 90, 120),
      (0.400, -90, 170), (0.0, 90, 120), (0.126, 0, 175)]  # fmt: skip
VEL_DEG = [85, 85, 100, 75, 130, 135, 135]  # KUKA data sheet [deg/s]
EFFORT = [320, 320, 176, 176, 110, 40, 40]  # [N m]
MASS = [4.0, 4.0, 3.9, 2.7, 1.7, 1.8, 0.3, 0.3]  # link_0..link_7 [kg], rough

# Collision primitives per link, in the link frame. Link i's frame is D-H frame i-1 turned by q_i
# about its z axis, so link 3's z runs along the upper arm (S at z=0, E at z=0.42) and link 5's z
# along the forearm (E at z=0, W at z=0.40); links 2 and 4 point their next segment along -y.
# Radii follow the real arm: about 0.065-0.07 m on the upper arm and forearm.
GEOMETRY: dict[int, list[str]] = {
    0: ['<origin xyz="0 0 0.075"/><geometry><cylinder radius="0.12" length="0.15"/></geometry>'],
    1: ['<origin xyz="0 0 0.255"/><geometry><cylinder radius="0.085" length="0.17"/></geometry>'],
    2: ['<origin xyz="0 0 0"/><geometry><sphere radius="0.085"/></geometry>',
        '<origin xyz="0 -0.08 0" rpy="1.5707963267948966 0 0"/>'
        '<geometry><cylinder radius="0.075" length="0.16"/></geometry>'],
    3: ['<origin xyz="0 0 0.21"/><geometry><cylinder radius="0.07" length="0.18"/></geometry>'],
    4: ['<origin xyz="0 0 0"/><geometry><sphere radius="0.08"/></geometry>',
        '<origin xyz="0 -0.07 0" rpy="1.5707963267948966 0 0"/>'
        '<geometry><cylinder radius="0.07" length="0.14"/></geometry>'],
    5: ['<origin xyz="0 0 0.225"/><geometry><cylinder radius="0.065" length="0.15"/></geometry>'],
    6: ['<origin xyz="0 0 0"/><geometry><sphere radius="0.075"/></geometry>'],
    7: ['<origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.052"/></geometry>'],
}  # fmt: skip


def _fmt(x: float) -> str:
    return repr(float(x))


def urdf_text() -> str:
    """Return the URDF document as a string."""
    out = [
        '<?xml version="1.0"?>',
        "<!-- KUKA LBR iiwa 14 R820 written for the planner toolkit (scripts/make_iiwa14_urdf.py).",
        "     Kinematics: exactly the standard D-H chain of Table 1 of Gong, Li and Zhang (IEEE",
        "     Access 2019): link i's frame is D-H frame i-1 rotated by q_i about z, and",
        "     iiwa_link_ee is D-H frame 7 (the flange). Joint limits of Table 1, velocity limits",
        "     from KUKA's data sheet, collision geometry of primitive shapes of the real size. -->",
        '<robot name="iiwa14">',
    ]
    for i in range(8):
        m = MASS[i]
        out.append(f'  <link name="iiwa_link_{i}">')
        out.append(
            f'    <inertial><origin xyz="0 0 0"/><mass value="{m}"/>'
            f'<inertia ixx="{0.02 * m:.4f}" ixy="0" ixz="0" iyy="{0.02 * m:.4f}" iyz="0"'
            f' izz="{0.01 * m:.4f}"/></inertial>'
        )
        for g in GEOMETRY[i]:
            out.append(f"    <collision>{g}</collision>")
            out.append(f"    <visual>{g}</visual>")
        out.append("  </link>")
    for i in range(1, 8):
        if i == 1:
            xyz, rpy = "0 0 0", "0 0 0"
        else:
            d, alpha, _ = DH[i - 2]
            xyz, rpy = f"0 0 {_fmt(d)}", f"{_fmt(math.radians(alpha))} 0 0"
        lim = math.radians(DH[i - 1][2])
        out += [
            f'  <joint name="iiwa_joint_{i}" type="revolute">',
            f'    <parent link="iiwa_link_{i - 1}"/><child link="iiwa_link_{i}"/>',
            f'    <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="0 0 1"/>',
            f'    <limit lower="{_fmt(-lim)}" upper="{_fmt(lim)}" effort="{EFFORT[i - 1]}"'
            f' velocity="{_fmt(math.radians(VEL_DEG[i - 1]))}"/>',
            "  </joint>",
        ]
    out += [
        '  <link name="iiwa_link_ee"/>',
        '  <joint name="iiwa_joint_ee" type="fixed">',
        '    <parent link="iiwa_link_7"/><child link="iiwa_link_ee"/>',
        f'    <origin xyz="0 0 {_fmt(DH[6][0])}" rpy="0 0 0"/>',
        "  </joint>",
        "</robot>",
        "",
    ]
    return "\n".join(out)


def main() -> None:
    """Write the URDF to the path given (default: urdf/iiwa14.urdf of this checkout)."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("out", nargs="?", default=str(Path(__file__).parents[1] / "urdf/iiwa14.urdf"))
    Path(ap.parse_args().out).write_text(urdf_text())


if __name__ == "__main__":
    main()
