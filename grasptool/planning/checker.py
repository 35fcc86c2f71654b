"""The C++ sphere checker of a robot in a scene (the planners' validity checker)."""

from __future__ import annotations

import numpy as np

from grasptool.errors import InputError
from grasptool.planning.scene import Constraint, Scene
from grasptool.robots.robot import Robot


def extension():
    """The compiled OMPL extension, or a clear error when the package was built without it."""
    try:
        from grasptool.planning import _ompl
    except ImportError as exc:
        raise InputError(
            "motion planning needs the compiled OMPL extension (grasptool.planning._ompl), which is "
            f"missing: {exc}. Install libompl-dev libeigen3-dev pybind11-dev and reinstall (pip install -e .)"
        ) from None
    return _ompl


def make_checker(robot: Robot, scene: Scene | None = None, base: np.ndarray | None = None,
                 constraint: Constraint | None = None, padding: float | None = None):
    ext = extension()
    m = robot.model
    links, centers, radii = robot.spheres
    chk = ext.Checker(list(m.parents), m.origins, m.axes, list(m.q_index), list(m.prismatic), links.tolist(),
                      centers, radii, m.dof, np.eye(4) if base is None else base)
    chk.set_limits(robot.lower.tolist(), robot.upper.tolist())
    chk.set_self_pairs(robot.self_pairs)
    if scene is not None:
        boxes = [o for o in scene.obstacles if o.type == "box"]
        cyls = [o for o in scene.obstacles if o.type == "cylinder"]
        balls = [o for o in scene.obstacles if o.type == "sphere"]
        if boxes:
            chk.set_boxes(np.array([o.matrix for o in boxes]), np.array([o.size for o in boxes]) / 2)
        if cyls:
            chk.set_cylinders(np.array([o.matrix for o in cyls]), np.array([o.radius for o in cyls]),
                              np.array([o.length for o in cyls]) / 2)
        if balls:
            chk.set_spheres(np.array([o.matrix[:3, 3] for o in balls]), np.array([o.radius for o in balls]))
        chk.set_padding(scene.padding if padding is None else padding)
    elif padding is not None:
        chk.set_padding(padding)
    if constraint is not None:
        chk.set_orientation_constraint(robot.model.link_index(constraint.link), np.eye(4), constraint.axis,
                                       constraint.direction, constraint.tolerance)
    return chk
