"""`auto`: several of the thesis's algorithms on one object, their grasps on one scale:
`plan(cloud, gripper, cfg)`.

The thesis gives each algorithm its objects: C-shapes (chapter 6) for objects a two-finger hand
closes across from the side, boundary grasps (chapter 4) for flat objects grasped from above,
PCA grasps (chapter 3) for elongated single views. Their own scores are not on one scale
(cshape's learned logit or gravity arm, boundary's gravity distance, pca's XOY angle).

`rank: calibrated` (the default) runs every member and ranks all their grasps by the chance
that the grasp holds, read off the member's own score by a one-feature logistic fit per member
on simulated trials of the public train objects (grasptool.sim.auto_training, the model in
configs/models/auto_calibration.json; docs/execute.md, "auto"). A member whose score says
nothing about success gets a flat line at its measured rate.

`rank: order` is the earlier rule: `choose` classes the object by its height over the table and
its narrowest footprint against the gripper and the members are tried in the class's order; the
first member with grasps answers (a flat 3 cm object, where C-shapes would put a horn through the
table, gets boundary's top-down grasps).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from grasptool.cloud import Cloud
from grasptool.config import CONFIG_ROOT, default_config_path, load_model, read_model_json
from grasptool.errors import ConfigError
from grasptool.grasp_types import GraspResult, Gripper
from grasptool.strict_model import StrictModel

ALGORITHM = "auto"

# member name -> (module under grasptool.grasping, config overrides): the same variants as
# `grasptool evaluate` (grasptool.sim.evaluate.VARIANTS), so a member here is the row there
MEMBERS = {
    "cshape-learned": ("cshape", {"mode": "best", "rank": "learned"}),
    "cshape-best": ("cshape", {"mode": "best", "rank": "gravity-sigma"}),
    "cshape": ("cshape", {}),
    "pca": ("pca", {}),
    "boundary": ("boundary", {}),
    "boundary-top": ("boundary", {"main_plane": "table"}),
    "random": ("baseline", {}),
}


DEFAULT_CALIBRATION = CONFIG_ROOT / "models" / "auto_calibration.json"
CALIBRATION_SCHEMA = "grasptool.auto-calibration/1"
# the score each member's calibration reads: cshape's learned order's modelled probability, the
# others' own grasp score
MEMBER_SCORE = {"cshape-learned": "learned_score"}


class AutoConfig(StrictModel):
    """How auto ranks its members' grasps, and the geometry of its classes."""

    # calibrated: every member, all grasps by modelled success; order: the class's fallback order
    rank: Literal["calibrated", "order"] = "calibrated"
    members: list[str] = Field(default_factory=lambda: ["cshape-learned", "boundary-top", "pca", "random"])
    calibration: str | None = None  # model JSON; None: configs/models/auto_calibration.json

    # a flat object: its top is lower above the table than a side grasp's finger band needs
    # (finger width + this clearance, the evaluation's `fits_gripper` rule read off the cloud)
    flat_clearance: float = Field(0.003, ge=0, le=0.05, description="m under the finger band")
    # the narrowest footprint must leave this much of the opening on each side for a side grasp
    width_margin: float = Field(0.004, ge=0, le=0.05, description="m each side of the opening")
    upright: list[str] = Field(default_factory=lambda: ["cshape-learned", "boundary-top", "pca", "random"])
    flat: list[str] = Field(default_factory=lambda: ["boundary-top", "cshape-learned", "pca", "random"])
    wide: list[str] = Field(default_factory=lambda: ["cshape-learned", "boundary-top", "pca", "random"])
    small_factor: float = Field(2.0, ge=0, le=10, description="footprint under this many finger widths: small")
    small_min_finger: float = Field(0.01, gt=0, le=0.1, description="m, shortest finger candidate")
    small_step: float = Field(0.005, gt=0, le=0.05, description="m between step points on a small outline")
    top_k: int = Field(5, ge=1, le=100, description="grasps returned (the first member's, then the next)")
    fill: bool = Field(False, description="fill up to top_k with the next members' grasps")
    table_plane: tuple[float, float, float, float] | None = None  # [a, b, c, d], normal up

    @model_validator(mode="after")
    def _known_members(self):
        for order in (self.upright, self.flat, self.wide, self.members):
            bad = [m for m in order if m not in MEMBERS]
            if bad or not order:
                raise ValueError(f"unknown auto members {bad or '(none)'} (known: {', '.join(MEMBERS)})")
        return self


@dataclass(frozen=True)
class MemberCalibration:
    """p(held) = 1 / (1 + exp(-(intercept + coef * (score - mean) / scale))) of one member's
    grasp score; coef 0 is the member's measured rate."""

    metric: str
    intercept: float
    coef: float
    mean: float
    scale: float
    examples: int
    held: int

    def probability(self, score) -> np.ndarray:
        z = self.intercept + self.coef * (np.asarray(score, float) - self.mean) / self.scale
        return 1.0 / (1.0 + np.exp(-z))

    def to_json(self) -> dict:
        return {"metric": self.metric, "intercept": float(self.intercept), "coef": float(self.coef),
                "mean": float(self.mean), "scale": float(self.scale), "examples": int(self.examples),
                "held": int(self.held)}


def load_calibration(path: str | Path | None = None) -> tuple[dict[str, MemberCalibration], dict]:
    """(member -> calibration, provenance) of the model at `path` (default DEFAULT_CALIBRATION).
    The provenance's `range` holds the [least, greatest] object geometry (auto.object_geometry's
    keys) of the poses it was fitted on."""
    path = Path(path or DEFAULT_CALIBRATION)
    d = read_model_json(path, CALIBRATION_SCHEMA, "the auto calibration", "an auto calibration")
    try:
        members = {k: MemberCalibration(**v) for k, v in d["members"].items()}
    except (KeyError, TypeError) as exc:
        raise ConfigError(f"{path}: bad auto calibration entry ({exc})") from exc
    unknown = sorted(set(members) - set(MEMBERS))
    if unknown:
        raise ConfigError(f"{path}: calibration of unknown auto members {unknown}")
    return members, dict(d.get("provenance", {}))


def grasp_score(name: str, grasp) -> float:
    """The score of `grasp` that member `name`'s calibration reads."""
    return float(grasp.metrics.get(MEMBER_SCORE.get(name, ""), grasp.score))


def load_config(path: str | Path | None = None, overrides: dict | None = None) -> AutoConfig:
    """configs/algorithms/auto.yaml when it exists (or `path`), with dotted-key overrides."""
    default = default_config_path("algorithms", "auto")
    return load_model(AutoConfig, path or (default if Path(default).exists() else None), overrides)


def object_geometry(points: np.ndarray, table_plane, viewpoint=None) -> dict:
    """The object's height over the table (98th percentile of its points' heights) and its
    footprint on the table: the narrowest and widest width of the projected points' convex hull
    (rotating calipers). Without a table the lowest point stands in for it, with z as up."""
    from scipy.spatial import ConvexHull

    pts = np.asarray(points, float)
    if table_plane is not None:
        n = np.asarray(table_plane[:3], float)
        n = n / np.linalg.norm(n)
        h = pts @ n + float(table_plane[3]) / np.linalg.norm(table_plane[:3])
    else:
        n = np.array([0.0, 0.0, 1.0])
        h = pts[:, 2] - pts[:, 2].min()
    # the footprint in the plane's own 2-D axes
    a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n, a)
    xy = np.c_[pts @ a, pts @ b]
    narrow = wide = 0.0
    try:
        hull = xy[ConvexHull(xy).vertices]
        edges = np.diff(np.vstack([hull, hull[:1]]), axis=0)
        edges /= np.maximum(np.linalg.norm(edges, axis=1, keepdims=True), 1e-12)
        widths = np.ptp(hull @ np.c_[-edges[:, 1], edges[:, 0]].T, axis=0)
        narrow, wide = float(widths.min()), float(np.ptp(hull, axis=0).max())
        wide = max(wide, float(widths.max()))
    except Exception:  # noqa: BLE001 - collinear footprint: no hull, widths stay 0
        pass
    return {"height": float(np.percentile(h, 98)), "narrow_width": narrow, "wide_width": wide}


def choose(cloud: Cloud, gripper: Gripper, cfg: AutoConfig | None = None, *, table_plane=None) -> tuple[str, list[str], dict]:
    """(object class, members in the order they are tried, the geometry read off the cloud).

    Classes: "flat" when the object's top is below a side grasp's finger band (finger width +
    flat_clearance), "wide" when even its narrowest footprint is wider than the opening less
    width_margin on each side, else "upright"."""
    cfg = cfg or AutoConfig()
    plane = table_plane if table_plane is not None else cfg.table_plane
    geo = object_geometry(cloud.points, plane)
    if geo["height"] < gripper.finger_width + cfg.flat_clearance:
        kind = "flat"
    elif geo["narrow_width"] > gripper.max_opening - 2 * cfg.width_margin:
        kind = "wide"
    else:
        kind = "upright"
    return kind, list(getattr(cfg, kind)), geo


def small_object_overrides(geo: dict, gripper: Gripper, cfg: AutoConfig) -> dict:
    """Boundary keys for an object whose footprint is under `small_factor` finger widths across
    (a 4 cm lemon under a 3 cm finger): finger candidates a quarter of its narrowest width long
    (at least `small_min_finger` m), step points every `small_step` m. The thesis lays finger
    candidates as straight segments of the hand's width along the outline; on so small an outline
    such a segment spans a third of the circumference and no pair passes the variance test.
    A finger still touches a round object at one point, so the shorter segment loses nothing."""
    if not 0 < geo["narrow_width"] < cfg.small_factor * gripper.finger_width:
        return {}
    return {"finger_width": max(cfg.small_min_finger, geo["narrow_width"] / 4), "step_radius": cfg.small_step}


def member_config(name: str, table_plane, extra: dict | None = None):
    """A member's default config with its variant's keys (and `extra` ones for boundary members),
    told where the table is."""
    import importlib

    module, overrides = MEMBERS[name]
    mod = importlib.import_module(f"grasptool.grasping.{module}")
    overrides = dict(overrides) | (dict(extra or {}) if module == "boundary" else {})
    if table_plane is not None:
        overrides |= {"cshape": {"table.mode": "plane", "table.plane": list(table_plane)},
                      "boundary": {"table_plane": list(table_plane)},
                      "baseline": {"table_plane": list(table_plane)}}.get(module, {})
    return mod, mod.load_config(None, overrides)


def plan(cloud: Cloud, gripper: Gripper, cfg: AutoConfig | None = None, *, table_plane=None,
         scene=None, rescan=None, obstacles=None) -> GraspResult:
    """Grasps from a portfolio of the thesis's algorithms, chosen per object (not in the thesis).

    `rank: calibrated`: every member (cshape-learned, boundary-top, pca, random) runs and all
    their grasps are ranked by the modelled chance that they hold (`metrics.auto_p`, a logistic
    calibration of each member's own score fitted on the public train part); `rank: order`, and
    objects outside the calibration's range: the first member in `choose`'s class order
    (upright, flat, wide) that finds any. docs/execute.md ("auto") gives the measurements.

    Parameters
    ----------
    cloud : Cloud
        The object's points (N, 3) in metres, z up.
    gripper : Gripper
        The hand every member plans for.
    cfg : AutoConfig, optional
        Members, rank and calibration file; default `configs/algorithms/auto.yaml`.
    table_plane : sequence of 4 floats, optional
        [a, b, c, d] of the table; `scene`'s wins. Without either the lowest point stands in.
    scene : SceneContext, optional
        The table.
    rescan : callable, optional
        `rescan(viewpoint) -> Cloud` lets the pca member move the camera (3.2.3).
    obstacles : (M, 3) ndarray, optional
        Points of other objects (m), for the members that search around them (cshape).

    Returns
    -------
    GraspResult
        `grasps` best first, each with its member (`metrics.auto_member`); `extra["auto"]` the
        class, the geometry it was chosen by and each member's first-grasp chance.

    Examples
    --------
    >>> from grasptool.grasping import auto
    >>> from grasptool.grasp_types import load_gripper
    >>> from grasptool.io.clouds import read_cloud
    >>> result = auto.plan(read_cloud("clouds/golden_box_notable.pcd"), load_gripper("lacquey_fetch"))
    >>> result.algorithm, result.grasps[0].metrics["auto_member"] in auto.load_config().members
    ('auto', True)
    """
    cfg = cfg or load_config()
    t0 = time.perf_counter()
    if scene is not None and getattr(scene, "table", None) is not None:
        table_plane = scene.table_plane
    plane = table_plane if table_plane is not None else cfg.table_plane
    kind, order, geo = choose(cloud, gripper, cfg, table_plane=plane)
    calibration, outside = None, []
    if cfg.rank == "calibrated":
        calibration, prov = load_calibration(cfg.calibration)
        # the fit says nothing about objects unlike any it saw (a 22 cm bottle, where the train
        # objects stand at most 12 cm): those keep the class's order
        outside = [k for k, (lo, hi) in prov.get("range", {}).items() if k in geo and not lo <= geo[k] <= hi]
        if outside:
            calibration = None
    if calibration is not None:
        missing = [m for m in cfg.members if m not in calibration]
        if missing:
            raise ConfigError(f"auto members without a calibration: {missing} (retrain: make train-auto-calibration)")
        order = list(cfg.members)
    timing: dict[str, float] = {"choose": time.perf_counter() - t0}
    tried, grasps, reasons, chosen, first_p = [], [], {}, None, {}
    small = small_object_overrides(geo, gripper, cfg)
    for name in order:
        mod, mcfg = member_config(name, plane, small)
        t1 = time.perf_counter()
        kwargs = {"table_plane": plane, "rescan": rescan} if MEMBERS[name][0] == "pca" else {}
        if obstacles is not None and MEMBERS[name][0] == "cshape":
            kwargs["obstacles"] = obstacles
        result = mod.plan(cloud, gripper, mcfg, **kwargs)
        timing[name] = time.perf_counter() - t1
        tried.append(name)
        if not result.grasps:
            reasons[name] = result.reason
            continue
        for g in result.grasps:
            g.metrics["auto_member"] = name
            if calibration is not None:
                g.metrics["auto_p"] = float(calibration[name].probability(grasp_score(name, g)))
        if calibration is not None:
            first_p[name] = round(result.grasps[0].metrics["auto_p"], 6)
        grasps += list(result.grasps)
        chosen = chosen or name
        if calibration is None and (not cfg.fill or len(grasps) >= cfg.top_k):
            break
    if calibration is not None and grasps:
        # one scale: the best modelled chance first; ties keep the members' order, then each
        # member's own (the sort is stable)
        grasps.sort(key=lambda g: -round(g.metrics["auto_p"], 9))
        chosen = grasps[0].metrics["auto_member"]
    timing["total"] = time.perf_counter() - t0
    rank = "calibrated" if calibration is not None else "order"
    extra = {"auto": {"rank": rank, "outside_calibration": outside, "class": kind, "order": order, "small_object": small, "tried": tried,
                      "chosen": chosen, "geometry": {k: round(v, 5) for k, v in geo.items()}, "no_grasp": reasons}}
    if calibration is not None:
        extra["auto"]["first_p"] = first_p
    reason = None if grasps else "no member found a grasp: " + "; ".join(f"{k}: {v}" for k, v in reasons.items())
    return GraspResult(ALGORITHM, grasps[: cfg.top_k], timing, reason, {}, extra)
