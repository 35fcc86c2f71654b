"""Object meshes for the corpus, built with trimesh at realistic sizes (metres).

Each mesh is in its resting pose: standing (or lying) on the plane z = 0, its footprint roughly
centred on the z axis. Revolved profiles for round things, extrusions and boxes for the rest;
parts are joined with manifold3d booleans so every mesh is one closed surface.
Objects follow the thesis: Table 6.5 (spray bottle, pistol, drill, racket, water bottle,
telephone handset, milk carton, Kinect, shampoo bottle), Table 3.4 (vase, oatmeal box), flat
objects for chapter 4, objects with handles and concavities for chapter 5, and "golden" shapes
with known geometry for tests.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import trimesh
from shapely.geometry import Point, Polygon
from trimesh.creation import box, cylinder, extrude_polygon, icosphere, revolve

SECTIONS = 48  # facets around a revolved profile: ~1.5 mm chord error at r = 5 cm


def _T(xyz=(0.0, 0.0, 0.0), rot=None) -> np.ndarray:
    """4x4 from a translation and an optional (axis, angle_deg) rotation."""
    T = np.eye(4)
    if rot is not None:
        axis, deg = rot
        T = trimesh.transformations.rotation_matrix(np.radians(deg), axis)
    T[:3, 3] = xyz
    return T


def _union(*meshes) -> trimesh.Trimesh:
    out = trimesh.boolean.union(list(meshes), engine="manifold")
    return _clean(out)


def _difference(a, *b) -> trimesh.Trimesh:
    return _clean(trimesh.boolean.difference([a, *b], engine="manifold"))


def _clean(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    mesh.merge_vertices()
    mesh.remove_unreferenced_vertices()
    mesh.fix_normals()
    return mesh


def _revolve(profile) -> trimesh.Trimesh:
    """Solid of revolution of a closed (r, z) profile that starts and ends on the axis."""
    pts = np.asarray(profile, dtype=np.float64)
    # trimesh wants a counter-clockwise outline for outward normals.
    area = 0.5 * np.sum(pts[:-1, 0] * pts[1:, 1] - pts[1:, 0] * pts[:-1, 1])
    if area < 0:
        pts = pts[::-1]
    return _clean(revolve(pts, sections=SECTIONS))


def _extrude_xy(coords, height, z0=0.0) -> trimesh.Trimesh:
    """Polygon in the xy plane extruded up by `height` from z0 (a flat-lying object)."""
    return extrude_polygon(Polygon(coords).buffer(0), height, transform=_T((0, 0, z0)))


def _extrude_xz(coords, depth) -> trimesh.Trimesh:
    """Polygon in the xz plane (a side profile) extruded along y, centred on y = 0."""
    m = extrude_polygon(Polygon(coords).buffer(0), depth)
    # polygon (x, y) -> (x, z); extrusion axis -> y
    m.apply_transform(np.array([[1, 0, 0, 0], [0, 0, -1, depth / 2], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float))
    return m


def _ellipsoid(radii, center, subdivisions=2) -> trimesh.Trimesh:
    m = icosphere(subdivisions=subdivisions, radius=1.0)
    m.apply_scale(radii)
    m.apply_translation(center)
    return m


def _rounded_rect(w, d, r, n=8) -> Polygon:
    return Polygon([(-w / 2 + r, -d / 2 + r), (w / 2 - r, -d / 2 + r), (w / 2 - r, d / 2 - r),
                    (-w / 2 + r, d / 2 - r)]).buffer(r, quad_segs=n)


# ---- thesis objects ------------------------------------------------------------------------

def spray_bottle():
    """Cleaner spray bottle: revolved body and neck, a trigger head on top."""
    body = _revolve([(0, 0), (0.042, 0), (0.045, 0.01), (0.045, 0.16), (0.036, 0.19), (0.016, 0.205),
                     (0.016, 0.225), (0, 0.225)])
    head = box((0.075, 0.032, 0.035), transform=_T((0.012, 0, 0.24)))
    nozzle = box((0.02, 0.016, 0.016), transform=_T((0.055, 0, 0.245)))
    trigger = box((0.012, 0.02, 0.05), transform=_T((0.038, 0, 0.205), rot=((0, 1, 0), -15)))
    return _union(body, head, nozzle, trigger)


def mug():
    """Mug: hollow revolved cup (r 4 cm, h 9.5 cm) with a half-torus handle."""
    cup = _revolve([(0, 0), (0.04, 0), (0.04, 0.095), (0.035, 0.095), (0.035, 0.007), (0, 0.007)])
    ring = trimesh.creation.torus(major_radius=0.028, minor_radius=0.006, major_sections=32, minor_sections=16)
    handle = _difference(ring, box((0.1, 0.1, 0.1), transform=_T((0, -0.05, 0))))  # keep y >= 0
    # ring plane xy -> xz: the half ring's diameter runs up the cup's side, its arc out along +x
    R = np.eye(4)
    R[:3, :3] = [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
    handle.apply_transform(_T((0.036, 0, 0.05)) @ R)
    return _union(cup, handle)


def water_bottle():
    """0.5 L water bottle: body r 3.3 cm, shoulder, neck and cap."""
    return _revolve([(0, 0), (0.031, 0), (0.033, 0.005), (0.033, 0.15), (0.03, 0.17), (0.016, 0.195),
                     (0.014, 0.2), (0.016, 0.2), (0.016, 0.222), (0, 0.222)])


def oatmeal_box():
    """Round oatmeal canister (r 6.4 cm, h 18 cm) with a slightly wider lid."""
    return _revolve([(0, 0), (0.064, 0), (0.064, 0.165), (0.066, 0.165), (0.066, 0.18), (0, 0.18)])


def vase():
    """Vase: curved hollow shell (5 mm wall), open at the top."""
    outer = [(0.04, 0.0), (0.058, 0.04), (0.066, 0.08), (0.058, 0.12), (0.038, 0.165), (0.03, 0.19),
             (0.034, 0.21), (0.042, 0.225)]
    inner = [(r - 0.005, z) for r, z in outer[::-1]]
    inner[0] = (0.037, 0.225)
    inner[-1] = (0.035, 0.008)
    return _revolve([(0, 0)] + outer + inner + [(0, 0.008)])


def shampoo_bottle():
    """Shampoo bottle: oval body (7 x 4.4 cm, 17 cm) and a flip cap."""
    body = extrude_polygon(_rounded_rect(0.07, 0.044, 0.02), 0.17)
    cap = extrude_polygon(_rounded_rect(0.045, 0.03, 0.012), 0.035, transform=_T((0, 0, 0.165)))
    return _union(body, cap)


def table_tennis_racket():
    """Table-tennis racket lying flat: round blade (15 x 16 cm, 1 cm thick), 10 cm handle."""
    blade = extrude_polygon(Point(0, 0).buffer(1.0, quad_segs=16), 0.01)
    blade.apply_scale((0.075, 0.08, 1.0))
    blade.apply_translation((0, 0, 0.0075))
    handle = box((0.026, 0.1, 0.025), transform=_T((0, -0.128, 0.0125)))
    return _union(blade, handle)


def milk_carton():
    """1 L gable-top milk carton: 7 x 7 x 19.5 cm body, 3 cm gable and a sealed fin."""
    body = box((0.07, 0.07, 0.195), transform=_T((0, 0, 0.0975)))
    gable = _extrude_xz([(-0.035, 0.195), (0.035, 0.195), (0.0, 0.225)], 0.07)
    fin = box((0.006, 0.07, 0.02), transform=_T((0, 0, 0.232)))
    return _union(body, gable, fin)


def wine_glass():
    """Wine glass: foot, stem and a 2.5 mm-walled bowl, open at the top."""
    return _revolve([(0, 0), (0.035, 0), (0.035, 0.004), (0.008, 0.008), (0.004, 0.02), (0.004, 0.085),
                     (0.02, 0.095), (0.035, 0.12), (0.04, 0.15), (0.038, 0.18), (0.035, 0.2),
                     (0.0325, 0.2), (0.0355, 0.18), (0.0375, 0.15), (0.0325, 0.122), (0.018, 0.1),
                     (0, 0.097)])


def teddy_bear():
    """Sitting teddy bear, about 22 cm tall: ellipsoids and spheres joined into one surface."""
    parts = [
        _ellipsoid((0.06, 0.055, 0.07), (0, 0, 0.075)),          # body
        _ellipsoid((0.045, 0.045, 0.045), (0, 0, 0.17)),         # head
        _ellipsoid((0.016, 0.016, 0.012), (-0.03, 0, 0.21)),     # ears
        _ellipsoid((0.016, 0.016, 0.012), (0.03, 0, 0.21)),
        _ellipsoid((0.02, 0.018, 0.016), (0, -0.043, 0.16)),     # snout
        _ellipsoid((0.022, 0.04, 0.022), (-0.06, -0.02, 0.1)),   # arms
        _ellipsoid((0.022, 0.04, 0.022), (0.06, -0.02, 0.1)),
        _ellipsoid((0.026, 0.045, 0.024), (-0.035, -0.05, 0.024)),  # legs, forward
        _ellipsoid((0.026, 0.045, 0.024), (0.035, -0.05, 0.024)),
    ]
    return _union(*parts)


def pistol():
    """Toy pistol lying on its side: side profile (19 x 13 cm) extruded 3 cm."""
    profile = [(0.0, 0.09), (0.19, 0.09), (0.19, 0.125), (0.02, 0.125), (0.0, 0.115),
               (0.0, 0.09)]
    grip = [(0.005, 0.095), (0.055, 0.095), (0.04, 0.0), (-0.01, 0.0), (-0.012, 0.02)]
    guard = Polygon([(0.05, 0.09), (0.09, 0.09), (0.085, 0.06), (0.055, 0.06)]).difference(
        Polygon([(0.058, 0.085), (0.082, 0.085), (0.078, 0.066), (0.06, 0.066)]))
    shape = Polygon(profile).union(Polygon(grip)).union(guard).buffer(0)
    m = extrude_polygon(shape, 0.03)
    m.apply_translation((-0.095, -0.0625, 0))
    return m


def electric_drill():
    """Cordless drill standing on its battery: battery pack, handle, motor body, chuck, bit."""
    battery = box((0.085, 0.065, 0.035), transform=_T((0, 0, 0.0175)))
    handle = box((0.04, 0.034, 0.13), transform=_T((0.005, 0, 0.095), rot=((0, 1, 0), 12)))
    body = cylinder(radius=0.03, height=0.17, sections=SECTIONS, transform=_T((0.035, 0, 0.18), rot=((0, 1, 0), 90)))
    chuck = cylinder(radius=0.019, height=0.045, sections=SECTIONS, transform=_T((0.14, 0, 0.18), rot=((0, 1, 0), 90)))
    bit = cylinder(radius=0.004, height=0.06, sections=16, transform=_T((0.19, 0, 0.18), rot=((0, 1, 0), 90)))
    return _union(battery, handle, body, chuck, bit)


def telephone_handset():
    """Classic telephone handset (21 cm) lying on its ear and mouth cups, the grip arched above."""
    a = np.linspace(np.radians(200), np.radians(340), 24)
    outer = [(0.125 * np.cos(t), 0.125 * np.sin(t) + 0.105) for t in a]
    inner = [(0.1 * np.cos(t), 0.1 * np.sin(t) + 0.105) for t in a[::-1]]
    arch = Polygon(outer + inner)
    cups = [Polygon([(x - 0.03, 0.0), (x + 0.03, 0.0), (x + 0.028, 0.035), (x - 0.028, 0.035)]) for x in (-0.09, 0.09)]
    shape = arch.union(cups[0]).union(cups[1]).buffer(0.002).buffer(-0.002)
    m = _extrude_xz(list(shape.exterior.coords)[:-1], 0.05)
    m.apply_translation((0, 0, -m.bounds[0][2]))
    return m


def kinect():
    """Kinect v1 sensor on its stand: 28 x 6.5 x 4 cm bar, neck, oval foot."""
    bar = box((0.28, 0.065, 0.04), transform=_T((0, 0, 0.07)))
    neck = cylinder(radius=0.012, height=0.04, sections=24, transform=_T((0, 0, 0.035)))
    foot = extrude_polygon(_rounded_rect(0.08, 0.07, 0.025), 0.018)
    return _union(bar, neck, foot)


# ---- chapter 4: flat objects ---------------------------------------------------------------

def plate():
    """Dinner plate: 24 cm across, 2 cm high, 4 mm thick dish."""
    return _revolve([(0, 0), (0.08, 0), (0.09, 0.004), (0.12, 0.018), (0.12, 0.02), (0.116, 0.02),
                     (0.088, 0.008), (0, 0.006)])


def book():
    """Book lying flat: 24 x 17 x 3 cm."""
    return box((0.24, 0.17, 0.03), transform=_T((0, 0, 0.015)))


def tray():
    """Serving tray: 35 x 25 cm, 2.5 cm rim, 4 mm walls and floor."""
    outer = box((0.35, 0.25, 0.025), transform=_T((0, 0, 0.0125)))
    pocket = box((0.342, 0.242, 0.03), transform=_T((0, 0, 0.004 + 0.015)))
    return _difference(outer, pocket)


def l_plate():
    """L-shaped plate: 20 x 15 cm legs 6 cm wide, 1 cm thick, lying flat."""
    return _extrude_xy([(-0.1, -0.075), (0.1, -0.075), (0.1, -0.015), (-0.04, -0.015), (-0.04, 0.075),
                        (-0.1, 0.075)], 0.01)


# ---- chapter 5: handles and concavities ----------------------------------------------------

def torus():
    """Ring lying flat: 6 cm centre radius, 1.5 cm tube radius."""
    m = trimesh.creation.torus(major_radius=0.06, minor_radius=0.015, major_sections=SECTIONS, minor_sections=16)
    m.apply_translation((0, 0, 0.015))
    return m


def u_part():
    """U-shaped part standing with the opening up: 12 x 12 cm, 2.5 cm arms, 4 cm deep."""
    return _extrude_xz([(-0.06, 0.0), (0.06, 0.0), (0.06, 0.12), (0.035, 0.12), (0.035, 0.025),
                        (-0.035, 0.025), (-0.035, 0.12), (-0.06, 0.12)], 0.04)


# ---- golden shapes (known geometry, for tests) ---------------------------------------------

def golden_cylinder():
    return cylinder(radius=0.03, height=0.15, sections=64, transform=_T((0, 0, 0.075)))


def golden_box():
    return box((0.06, 0.08, 0.12), transform=_T((0, 0, 0.06)))


def golden_sphere():
    m = icosphere(subdivisions=3, radius=0.035)  # 642 vertices: < 0.2 mm from the true sphere
    m.apply_translation((0, 0, 0.035))
    return m


def golden_plate():
    return box((0.15, 0.10, 0.004), transform=_T((0, 0, 0.002)))


# name -> (builder, group); groups: thesis (Tables 3.4 / 6.5), flat (ch. 4), concave (ch. 5), golden
OBJECTS: dict[str, tuple[Callable[[], trimesh.Trimesh], str]] = {
    "spray_bottle": (spray_bottle, "thesis"),
    "mug": (mug, "concave"),
    "water_bottle": (water_bottle, "thesis"),
    "oatmeal_box": (oatmeal_box, "thesis"),
    "vase": (vase, "thesis"),
    "shampoo_bottle": (shampoo_bottle, "thesis"),
    "table_tennis_racket": (table_tennis_racket, "thesis"),
    "milk_carton": (milk_carton, "thesis"),
    "wine_glass": (wine_glass, "thesis"),
    "teddy_bear": (teddy_bear, "thesis"),
    "pistol": (pistol, "thesis"),
    "electric_drill": (electric_drill, "thesis"),
    "telephone_handset": (telephone_handset, "thesis"),
    "kinect": (kinect, "thesis"),
    "plate": (plate, "flat"),
    "book": (book, "flat"),
    "tray": (tray, "flat"),
    "l_plate": (l_plate, "flat"),
    "torus": (torus, "concave"),
    "u_part": (u_part, "concave"),
    "golden_cylinder": (golden_cylinder, "golden"),
    "golden_box": (golden_box, "golden"),
    "golden_sphere": (golden_sphere, "golden"),
    "golden_plate": (golden_plate, "golden"),
}


def make(name: str) -> trimesh.Trimesh:
    """Build one corpus object by name, resting on z = 0 with its footprint centred at the origin."""
    try:
        builder = OBJECTS[name][0]
    except KeyError:
        raise KeyError(f"unknown object {name!r} (known: {', '.join(OBJECTS)})") from None
    mesh = builder()
    lo, hi = mesh.bounds
    mesh.apply_translation((-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]))
    return mesh
