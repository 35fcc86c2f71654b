"""URDF of a gripper config with real joints, for pybullet.

The base link's frame is the grasp frame of DESIGN.md (x closing, z approach, origin between the
fingertips), so placing the base at a grasp's pose puts the gripper where the grasp says.

- parallel: two prismatic fingers, joint value 0 = fully open, positive = closing.
- underactuated (Lacquey-Fetch-like): per finger a proximal and a distal phalanx on revolute
  joints about the grasp y axis (positive = curling inwards); the coupling that makes the distal
  phalanx curl once the proximal one is stopped is done by the executor's motor control
  (`grasptool.sim.execute`), as a tendon would.
"""

from __future__ import annotations

from dataclasses import dataclass

from grasptool.grasp_types import Gripper

FINGER_MASS = 0.1  # kg per finger link; lighter links make bullet's solver converge slowly on the grip force
# kg m^2 added to every phalanx: the drive's inertia reflected through gear and tendon. Without
# it a 0.1 kg phalanx under the explicit grip torque is unstable in contact (measured: flung
# objects); with it the under-actuated grasps of tests/test_sim.py hold.
DRIVE_INERTIA = 0.002


@dataclass(frozen=True)
class GripperModel:
    """The URDF text plus which pybullet link/joint indices are which."""

    urdf: str
    left: tuple[int, ...]  # joint (= link) indices of the left finger, palm to tip
    right: tuple[int, ...]
    kind: str
    finger_lengths: tuple[float, ...]  # per phalanx along the approach axis (m)
    boxes: tuple = ()  # (link index, centre in the link frame, full size) per link; palm = -1

    @property
    def proximal(self) -> tuple[int, int]:
        return self.left[0], self.right[0]

    @property
    def distal(self) -> tuple[int, ...]:
        return tuple(self.left[1:]) + tuple(self.right[1:])

    @property
    def joints(self) -> tuple[int, ...]:
        return tuple(self.left) + tuple(self.right)


def _box_inertia(mass: float, size, extra: float = 0.0) -> str:
    x, y, z = size
    ixx = mass * (y * y + z * z) / 12 + extra
    iyy = mass * (x * x + z * z) / 12 + extra
    izz = mass * (x * x + y * y) / 12 + extra
    return f'<inertia ixx="{ixx:.8g}" ixy="0" ixz="0" iyy="{iyy:.8g}" iyz="0" izz="{izz:.8g}"/>'


def _fmt(v) -> str:
    return " ".join(f"{float(a):.6g}" for a in v)


def _link(name: str, mass: float, size, center, inertial_at_origin: bool = False, rgba="0.3 0.3 0.35 1",
          extra_inertia: float = 0.0) -> str:
    com = (0, 0, 0) if inertial_at_origin else center
    return f"""  <link name="{name}">
    <inertial><origin xyz="{_fmt(com)}"/><mass value="{mass:.6g}"/>{_box_inertia(mass, size, extra_inertia)}</inertial>
    <visual><origin xyz="{_fmt(center)}"/><geometry><box size="{_fmt(size)}"/></geometry><material name="{name}_m"><color rgba="{rgba}"/></material></visual>
    <collision><origin xyz="{_fmt(center)}"/><geometry><box size="{_fmt(size)}"/></geometry></collision>
  </link>
"""


def _joint(name, kind, parent, child, origin, axis, lower, upper, effort, velocity) -> str:
    return f"""  <joint name="{name}" type="{kind}">
    <parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{_fmt(origin)}"/><axis xyz="{_fmt(axis)}"/>
    <limit lower="{lower:.6g}" upper="{upper:.6g}" effort="{effort:.6g}" velocity="{velocity:.6g}"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
"""


def gripper_model(g: Gripper) -> GripperModel:
    """URDF of `g`: the palm is the (floating) base, joints are the fingers'."""
    t, fw, fd, pd = g.finger_thickness, g.finger_width, g.finger_depth, g.palm_depth
    palm_size = (max(g.outer_width, g.max_opening + 2 * t), g.palm_height or fw, pd)
    n_fingers_links = 2 if g.kind == "parallel" else 2 * max(g.phalanges, 2)
    palm_mass = max(g.mass - FINGER_MASS * n_fingers_links, 0.1)
    # The palm's inertial frame sits at the link origin (the grasp frame): pybullet reports and
    # drives a base by its inertial frame, so this keeps "base pose" == "grasp pose".
    parts = [f'<?xml version="1.0"?>\n<robot name="{g.name}">\n']
    off = 0
    parts.append(_link("palm", palm_mass, palm_size, (0, 0, -fd - pd / 2), inertial_at_origin=True))
    boxes = [(-1, (0.0, 0.0, -fd - pd / 2), palm_size)]
    x0 = g.max_opening / 2 + t / 2  # finger centre line at full opening
    if g.kind == "parallel":
        travel = (g.max_opening - g.min_opening) / 2
        size = (t, fw, fd)
        for i, (side, sign) in enumerate((("left", -1), ("right", 1))):
            parts.append(_link(f"finger_{side}", FINGER_MASS, size, (0, 0, -fd / 2), rgba="0.8 0.5 0.2 1"))
            boxes.append((off + i, (0.0, 0.0, -fd / 2), size))
            parts.append(_joint(f"finger_{side}_joint", "prismatic", "palm", f"finger_{side}",
                                (sign * x0, 0, 0), (-sign, 0, 0), 0.0, travel, g.max_force, 1.0))
        return GripperModel("".join(parts) + "</robot>\n", (off,), (off + 1,), "parallel", (fd,), tuple(boxes))
    # under-actuated: equal phalanges hinged at the palm face (z = -fd), curling about +-y
    n = max(g.phalanges, 2)
    length = fd / n
    idx = off
    left: list[int] = []
    right: list[int] = []
    for side, sign in (("left", -1), ("right", 1)):
        parent = "palm"
        for k in range(n):
            name = f"{side}_phalanx{k + 1}"
            parts.append(_link(name, FINGER_MASS, (t, fw, length), (0, 0, length / 2), rgba="0.8 0.5 0.2 1",
                               extra_inertia=DRIVE_INERTIA))
            boxes.append((idx, (0.0, 0.0, length / 2), (t, fw, length)))
            origin = (sign * x0, 0, -fd) if k == 0 else (0, 0, length)
            upper = 1.3 if k == 0 else 1.6
            # rotating (0,0,1) about +y moves it towards +x: inwards for the left finger
            parts.append(_joint(f"{name}_joint", "revolute", parent, name, origin, (0, -sign, 0), 0.0, upper,
                                g.max_force * fd, 4.0))
            (left if side == "left" else right).append(idx)
            idx += 1
            parent = name
    return GripperModel("".join(parts) + "</robot>\n", tuple(left), tuple(right), "underactuated",
                        tuple([length] * n), tuple(boxes))
