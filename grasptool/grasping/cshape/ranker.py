"""Learned order of C-shape candidates: a logistic model of "this grasp holds" over the
candidates' own planning metrics (not in the thesis; docs/cshape.md, "rank: learned").

The model only re-orders the `shortlist` candidates nearest the object's centre estimate (rank
gravity's head); everything else stays in gravity order. It is trained by
grasptool.sim.ranker_training on simulated lift-and-hold trials of such shortlists, and stored
as plain JSON (feature names, standardisation, coefficients): scoring is a dot product, with no
learning library at planning time.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grasptool.config import CONFIG_ROOT, read_model_json
from grasptool.errors import ConfigError

DEFAULT_MODEL = CONFIG_ROOT / "models" / "cshape_ranker.json"
SCHEMA = "grasptool.cshape-ranker/1"
# Per-candidate metrics the planner emits (cshape.plan, rank gravity), plus the two features
# relative to the shortlist: how much farther from the centre than the most central candidate,
# and how high on the object.
FEATURES = ("gravity_arm", "arm_excess", "spin_lever", "tilt_lever", "across_load", "sigma", "variance",
            "contact_width", "extent", "log_enclosed", "log_side_points", "round", "closing_up", "approach_up",
            "relative_height", "object_height")


def feature_matrix(metrics: list[dict]) -> np.ndarray:
    """(n, len(FEATURES)) features of one pose's candidates, given in gravity order (the first
    is the most central). Needs the support metrics (a table was found)."""
    if not metrics:
        return np.zeros((0, len(FEATURES)))
    arm0 = min(float(m["gravity_arm"]) for m in metrics)
    rows = []
    for m in metrics:
        f = {"arm_excess": float(m["gravity_arm"]) - arm0,
             "log_enclosed": float(np.log1p(m["enclosed_points"])),
             "log_side_points": float(np.log1p(m["side_points"])),
             "round": float(bool(m["round"])),
             "relative_height": float(m["height"]) / max(float(m["object_height"]), 1e-3)}
        rows.append([f[k] if k in f else float(m[k]) for k in FEATURES])
    return np.asarray(rows, float)


@dataclass(frozen=True)
class RankerModel:
    features: tuple[str, ...]
    mean: np.ndarray
    scale: np.ndarray
    coef: np.ndarray
    intercept: float
    shortlist: int
    provenance: dict

    def score(self, X: np.ndarray) -> np.ndarray:
        """Modelled probability that each candidate holds."""
        z = ((X - self.mean) / self.scale) @ self.coef + self.intercept
        return 1.0 / (1.0 + np.exp(-z))

    def to_json(self) -> dict:
        return {"schema": SCHEMA, "features": list(self.features), "mean": self.mean.tolist(),
                "scale": self.scale.tolist(), "coef": self.coef.tolist(), "intercept": float(self.intercept),
                "shortlist": int(self.shortlist), "provenance": self.provenance}


def load_model(path: str | Path | None = None) -> RankerModel:
    """The model at `path` (default DEFAULT_MODEL, the one trained on the corpus)."""
    path = Path(path or DEFAULT_MODEL)
    d = read_model_json(path, SCHEMA, "the C-shape ranker model", "a C-shape ranker model")
    if tuple(d["features"]) != FEATURES:
        raise ConfigError(f"{path}: the model's features {d['features']} are not this version's {list(FEATURES)}; "
                          "retrain it (make train-cshape-ranker)")
    return RankerModel(tuple(d["features"]), np.asarray(d["mean"], float), np.asarray(d["scale"], float),
                       np.asarray(d["coef"], float), float(d["intercept"]), int(d["shortlist"]),
                       dict(d.get("provenance", {})))


def reorder(metrics: list[dict], model: RankerModel) -> list[int]:
    """Indices of the candidates (in gravity order) best first: the model's shortlist by
    modelled success (ties keep gravity order), then the rest as they were. Each shortlisted
    candidate's score is stored in its metrics ("learned_score")."""
    head = min(model.shortlist, len(metrics))
    p = model.score(feature_matrix(metrics[:head]))
    for m, s in zip(metrics[:head], p):
        m["learned_score"] = float(s)
    order = sorted(range(head), key=lambda i: (-round(float(p[i]), 9), i))
    return order + list(range(head, len(metrics)))
