"""How an object's weight loads a two-finger pinch.

A pinch with contacts at the grasp position ± w/2 along the closing line c carries the weight
(applied at the object's centre estimate, along -up) as a force and a torque about the grasp
position. The torque's part about c turns the object in the pinch, and only the contacts'
torsional friction resists it; its part across c tilts the object out of the pinch, resisted by
a friction couple over the grip width; the force's part across c is carried by the contacts'
friction. These three are features of the learned C-shape order (cshape.ranker); they need no
mass, only the geometry.

A ranking by the grip force that a soft-finger point-contact model derives from them (torsion
γN, friction μN) was measured worse than the plain gravity arm (docs/cshape.md).
"""

from __future__ import annotations

import numpy as np


def pinch_levers(position, closing, centre, up) -> dict:
    """The weight's torque about the grasp position, per unit weight (m): its part about the
    closing line ("spin_lever") and across it ("tilt_lever"), and the part of the weight across
    the closing line ("across_load", unitless)."""
    c = np.asarray(closing, float)
    c = c / np.linalg.norm(c)
    g = -np.asarray(up, float) / np.linalg.norm(up)
    lever = np.asarray(centre, float) - np.asarray(position, float)
    torque = np.cross(lever, g)
    along = float(torque @ c)
    return {"spin_lever": abs(along), "tilt_lever": float(np.linalg.norm(torque - along * c)),
            "across_load": float(np.linalg.norm(g - (g @ c) * c))}
