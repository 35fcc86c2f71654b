"""An algorithm's intermediate features read back from its MCAP log, as drawable layers.

Every grasp command logs its key steps as Foxglove messages (SceneUpdate entities with lines,
spheres, arrows and cubes; PointCloud topics such as per-point concavity colours; the frames it
builds as FrameTransforms). Reading the log means a picture shows those steps with no change to
the algorithms. `DEFAULT_TOPICS` names the readable subset per algorithm (taken from real logs of
the bundled clouds); any other topic can be chosen by name, optionally one entity of it
(`TOPIC#ENTITY`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from grasptool.errors import InputError

# Topics drawn by default per algorithm: the steps the thesis shows in its figures, not the
# final grasps (drawn from the grasp JSON) nor the raw input (drawn as the cloud).
DEFAULT_TOPICS: dict[str, list[str]] = {
    # concave hull of the XOY projection + principal axis, graspable zone, the PCA frame,
    # the accepted scan-line candidates
    "pca": ["/pca/features", "/pca/graspable_zone", "/tf#pca_object", "/pca/candidates"],
    # main plane, concave hull of the boundary, step points, gravity centre (Fig 4.x)
    "boundary": ["/boundary/obb#main_plane", "/boundary/hull", "/boundary/step_points",
                 "/boundary/gravity_center"],
    # boundary points, unseen points, table outline, the C-shapes that passed
    "cshape": ["/cshape/boundary", "/cshape/table", "/cshape/candidates#cshape_ok"],
    # concavity value per point (colours), salient points, region boundaries and chords
    "concavity": ["/concavity/values", "/concavity/salient", "/concavity/regions"],
}
# Legend names for primitives the logs tell apart only by colour (the mcaplog palette):
# topic -> {(kind, rgb rounded to 2 decimals or None for any colour): label}
_G, _Y, _R, _E, _P = (0.2, 0.8, 0.3), (0.95, 0.8, 0.1), (0.9, 0.2, 0.2), (0.6, 0.6, 0.6), (0.6, 0.2, 0.8)
LABELS: dict[str, dict[tuple, str]] = {
    "/pca/features": {("lines", _Y): "concave hull (XOY)", ("lines", _R): "principal axis"},
    "/pca/graspable_zone": {("points", None): "graspable zone"},
    "/pca/candidates": {("boxes", None): "candidates (scan lines)", ("arrows", None): "candidate approach"},
    "/boundary/gravity_center": {("points", None): "gravity centre"},
    "/concavity/values": {("points", None): "concavity per point (blue low, red high)"},
    "/concavity/salient": {("points", None): "salient concave points"},
    "/concavity/regions": {("lines", _G): "region hull C", ("lines", _E): "region hull E",
                           ("lines", _Y): "region boundary", ("segments", _P): "chords (hand width)",
                           ("points", None): "step points", ("boxes", None): "region box"},
    "/cshape/candidates": {("segments", _G): "C-shapes passed"},
    "/cshape/boundary": {("points", None): "boundary points"},
}
MAX_SEGMENTS = 250      # per layer: a thinned line list stays readable
MAX_BOXES = 15          # per layer (5 grippers of 3 boxes): candidate grippers beyond this only clutter the picture


@dataclass
class Layer:
    """One drawable thing: kind is points | lines | segments | boxes | arrows | frame."""
    label: str
    kind: str
    data: list = field(default_factory=list)   # points: (N,3); lines: [(M,3)]; segments/arrows: (K,2,3); boxes: [(8,3)]; frame: 4x4
    color: tuple = (0.5, 0.5, 0.5, 1.0)       # one RGBA for the layer
    colors: np.ndarray | None = None          # points: per-point RGBA (N,4) in [0,1]
    size: float = 0.0                         # points: sphere diameter (m) when known


def _rgba(c) -> tuple:
    return (float(c.r), float(c.g), float(c.b), float(c.a) if c.a > 0 else 1.0)


def _matrix(position, orientation) -> np.ndarray:
    m = np.eye(4)
    q = np.array([orientation.x, orientation.y, orientation.z, orientation.w], float)
    m[:3, :3] = Rotation.from_quat(q).as_matrix() if np.linalg.norm(q) > 1e-12 else np.eye(3)
    m[:3, 3] = [position.x, position.y, position.z]
    return m


def _pose(p) -> np.ndarray:
    return _matrix(p.position, p.orientation)


def _apply(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    return pts @ m[:3, :3].T + m[:3, 3]


def _points(pts) -> np.ndarray:
    return np.array([[p.x, p.y, p.z] for p in pts], float).reshape(-1, 3)


def _group(eid: str) -> str:
    """candidate_3 / grasp0 -> candidate / grasp: one legend entry per family of entities."""
    return re.sub(r"_?\d+$", "", eid) or eid


def parse_selection(topics: list[str]) -> dict[str, set[str] | None]:
    """['/a', '/b#x', '/b#y'] -> {'/a': None (all entities), '/b': {'x', 'y'}}."""
    sel: dict[str, set[str] | None] = {}
    for t in topics:
        topic, _, ent = t.partition("#")
        if not ent:
            sel[topic] = None
        elif sel.get(topic, set()) is not None:
            sel.setdefault(topic, set()).add(ent)
    return sel


def _cloud_layer(topic: str, msg, world: np.ndarray) -> Layer:
    fields = {f.name: f for f in msg.fields}
    if not all(k in fields for k in "xyz"):
        raise InputError(f"{topic}: point cloud without x, y, z fields")
    raw = np.frombuffer(msg.data, dtype=np.uint8).reshape(-1, msg.point_stride)
    xyz = np.stack([raw[:, fields[k].offset:fields[k].offset + 4].copy().view("<f4")[:, 0] for k in "xyz"], 1)
    xyz = _apply(world @ _pose(msg.pose), xyz.astype(float))
    colors = None
    if all(k in fields for k in ("red", "green", "blue")):
        cols = [raw[:, fields[k].offset] for k in ("red", "green", "blue", "alpha") if k in fields]
        colors = np.stack(cols, 1).astype(float) / 255.0
        if colors.shape[1] == 3:
            colors = np.hstack([colors, np.ones((len(colors), 1))])
        colors[:, 3] = 1.0  # opaque on paper, whatever the viewer's alpha
    label = topic.rstrip("/").rsplit("/", 1)[-1].replace("_", " ")
    return Layer(label, "points", xyz, colors=colors)


def _thin(segs: np.ndarray, limit: int) -> np.ndarray:
    """At most `limit` segments, keeping connected runs whole (a C-shape drawn as a line list
    stays a C, not dashes): evenly spaced runs, deterministic."""
    segs = np.asarray(segs, float).reshape(-1, 2, 3)
    if len(segs) <= limit:
        return segs
    joined = np.all(np.isclose(segs[1:, 0], segs[:-1, 1], atol=1e-9), axis=1)
    starts = np.flatnonzero(np.concatenate([[True], ~joined]))
    ends = np.append(starts[1:], len(segs))
    mean_run = len(segs) / len(starts)
    keep_n = max(1, min(len(starts), int(limit // mean_run)))
    pick = np.unique(np.linspace(0, len(starts) - 1, keep_n).round().astype(int))
    idx = np.concatenate([np.arange(starts[k], ends[k]) for k in pick])
    return segs[idx[:max(limit, ends[pick[0]] - starts[pick[0]])]]


def _entity_layers(ent, world: np.ndarray) -> list[Layer]:
    base = world
    label = _group(ent.id).replace("_", " ")
    out: list[Layer] = []
    for ln in ent.lines:
        pts = _apply(base @ _pose(ln.pose), _points(ln.points))
        if not len(pts):
            continue
        col = _rgba(ln.color)
        if ln.type == 2:  # LINE_LIST: separate segments
            segs = pts[: len(pts) // 2 * 2].reshape(-1, 2, 3)
            out.append(Layer(label, "segments", _thin(segs, MAX_SEGMENTS), col))
        else:
            if ln.type == 1 and len(pts) > 2:  # LINE_LOOP
                pts = np.vstack([pts, pts[:1]])
            out.append(Layer(label, "lines", [pts], col))
    if len(ent.spheres):
        centres = np.array([_apply(base @ _pose(s.pose), np.zeros((1, 3)))[0] for s in ent.spheres])
        cols = np.array([_rgba(s.color) for s in ent.spheres])
        out.append(Layer(label, "points", centres, tuple(cols[0]), colors=cols,
                         size=float(np.mean([s.size.x for s in ent.spheres]))))
    if len(ent.cubes):
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float) / 2
        boxes = [_apply(base @ _pose(c.pose), signs * [c.size.x, c.size.y, c.size.z]) for c in ent.cubes]
        out.append(Layer(label, "boxes", boxes, _rgba(ent.cubes[0].color)))
    if len(ent.arrows):
        arr = []
        for a in ent.arrows:
            m = base @ _pose(a.pose)
            arr.append([m[:3, 3], m[:3, 3] + m[:3, 0] * (a.shaft_length + a.head_length)])
        out.append(Layer(label, "arrows", np.array(arr), _rgba(ent.arrows[0].color)))
    return out


def _merge(layers: list[Layer]) -> list[Layer]:
    """Same label, kind and colour -> one layer (ten candidate entities = one legend entry)."""
    merged: dict[tuple, Layer] = {}
    for ly in layers:
        key = (ly.label, ly.kind, ly.color if ly.kind not in ("points", "boxes") else None)
        if key not in merged:
            merged[key] = ly
            continue
        m = merged[key]
        if ly.kind in ("lines", "boxes"):
            m.data = list(m.data) + list(ly.data)
        elif ly.kind in ("segments", "arrows"):
            m.data = np.concatenate([m.data, ly.data])
        elif ly.kind == "points":
            m.data = np.vstack([m.data, ly.data])
            if m.colors is not None and ly.colors is not None:
                m.colors = np.vstack([m.colors, ly.colors])
            else:
                m.colors = None
    for m in merged.values():
        if m.kind == "boxes":
            m.data = m.data[:MAX_BOXES]
        elif m.kind == "segments":
            m.data = _thin(np.asarray(m.data), MAX_SEGMENTS)
    return list(merged.values())


def log_topics(path) -> dict[str, str]:
    """topic -> schema name of every channel in the MCAP log."""
    from mcap.reader import make_reader

    with open(_check(path), "rb") as fh:
        try:
            summary = make_reader(fh).get_summary()
        except Exception as exc:  # the mcap library raises several unrelated types on bad files
            raise InputError(f"{path}: not a readable MCAP log ({exc})") from None
    if summary is None:
        return {}
    return {ch.topic: summary.schemas[ch.schema_id].name for ch in summary.channels.values()}


def _check(path) -> Path:
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: MCAP log not found")
    return p


def default_topics(algorithm: str, available: dict[str, str]) -> list[str]:
    """The algorithm's default topics present in the log; for an algorithm without defaults,
    every scene topic except final grasps and the input cloud."""
    chosen = [t for t in DEFAULT_TOPICS.get(algorithm, []) if t.partition("#")[0] in available]
    if chosen:
        return chosen
    return [t for t, s in available.items() if s == "foxglove.SceneUpdate" and "grasp" not in t
            and not t.endswith("/input")]


def read_layers(path, topics: list[str], frame: str = "world", strict: bool = True) -> list[Layer]:
    """Layers of the chosen topics (`TOPIC` or `TOPIC#ENTITY`), in `frame` (FrameTransforms of
    the log resolve entities in other frames). The last message of a topic wins for each entity
    id, as in a viewer at the end of the log. Raises InputError naming unknown topics, and
    (`strict`) unknown entities; not strict, a topic without the named entities is drawn whole
    (a run without a grasp has no passing C-shape: its rejected ones say why)."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    available = log_topics(path)
    sel = parse_selection(topics)
    unknown = [t for t in sel if t not in available]
    if unknown:
        raise InputError(f"{path}: no topic {', '.join(unknown)} in the log (has: {', '.join(sorted(available))})")
    tf: dict[str, tuple[str, np.ndarray]] = {}
    scene: dict[str, dict[str, object]] = {}
    clouds: dict[str, object] = {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        for schema, ch, _msg, dec in reader.iter_decoded_messages():
            name = schema.name if schema else ""
            if name == "foxglove.FrameTransform":
                tf[dec.child_frame_id] = (dec.parent_frame_id, _matrix(dec.translation, dec.rotation))
            if ch.topic not in sel:
                continue
            if name == "foxglove.SceneUpdate":
                ents = scene.setdefault(ch.topic, {})
                for e in dec.entities:
                    ents[e.id] = e
            elif name == "foxglove.PointCloud":
                clouds[ch.topic] = dec

    def to_frame(f: str) -> np.ndarray:
        m, seen = np.eye(4), set()
        while f != frame and f in tf and f not in seen:  # walk up to the picture's frame
            seen.add(f)
            parent, t = tf[f]
            m, f = t @ m, parent
        return m

    layers: list[Layer] = []
    for topic, ents in sel.items():
        mine: list[Layer] = []
        if available[topic] == "foxglove.FrameTransform":
            if ents is not None and not ents & set(tf) and not strict:
                ents = None
            for child in sorted(tf):
                if ents is None or child in ents:
                    mine.append(Layer(f"{child} frame", "frame", to_frame(child)))
        elif topic in clouds:
            msg = clouds[topic]
            mine.append(_cloud_layer(topic, msg, to_frame(msg.frame_id)))
        else:
            found = scene.get(topic, {})
            if ents is not None and not ents & set(found) and not strict:
                ents = None
            if ents is not None and not ents & set(found):
                raise InputError(f"{path}: topic {topic} has no entity {', '.join(sorted(ents))} "
                                 f"(has: {', '.join(sorted(found))})")
            mine = _merge([ly for eid, e in found.items() if ents is None or eid in ents
                           for ly in _entity_layers(e, to_frame(e.frame_id))])
        names = LABELS.get(topic, {})
        for ly in mine:
            rgb = tuple(round(v, 2) for v in ly.color[:3])
            ly.label = names.get((ly.kind, rgb), names.get((ly.kind, None), ly.label))
        layers.extend(mine)
    return layers
