"""What a corpus cloud's ground-truth sidecar (`<cloud>.gt.json`) tells beyond the points: the
cameras of a two-camera scan, a renderer of new views of the same scene (the camera move of
thesis 3.2.3), and the table. Used by `pca` and by the reproductions of Tables 3.1 and 3.4."""

from __future__ import annotations

import functools

import numpy as np

from grasptool.cloud import Cloud
from grasptool.errors import InputError
from grasptool.io.meshes import load_sidecar, sidecar_path
from grasptool.perception import scan as scanning  # lazy: the renderer (open3d) loads at a re-scan, not at import


def sidecar_viewpoints(path) -> np.ndarray:
    """(hand, head) camera positions of a two-camera scan's sidecar (cameras named head/hand;
    otherwise in the sidecar's order)."""
    gt = load_sidecar(path)
    cams = gt.cameras
    if len(cams) < 2:
        raise InputError(f"{gt.path}: the sidecar lists {len(cams)} camera(s); two-camera mode needs 2")
    names = [str(c.get("name", "")) for c in cams]
    if "hand" in names and "head" in names:
        cams = [cams[names.index("hand")], cams[names.index("head")]]
    return np.array([c["position"] for c in cams[:2]], float)


def sidecar_rescan(cloud_path):
    """A re-scan from a new camera position for the camera move of 3.2.3, when the input has a
    sidecar with the object's mesh: the sidecar's scene (mesh, table, the first camera's
    sensor model) is rendered again from the new viewpoint, looking at the object's centre,
    and the object's points (rendered labels) are returned. None without a sidecar."""
    if not sidecar_path(cloud_path).exists():
        return None
    gt = load_sidecar(cloud_path)
    if not gt.objects or not gt.cameras:
        return None

    @functools.cache
    def scene_and_target():  # built at the first re-scan (its meshes load trimesh): most calls need none
        scene = scanning.scene_from_sidecar(gt)
        return scene, scanning.scene_center(scene.objects)

    def rescan(viewpoint):
        scene, target = scene_and_target()
        _, camera, _ = scene.cameras[0]
        scan = scanning.render(scene.objects, camera, scanning.look_at(viewpoint, target), table=scene.table,
                               noise=scene.noise, seed=scene.seed + 1, name="moved")
        keep = scan.labels == 1
        if not keep.any():
            raise InputError(f"{cloud_path}: the moved camera does not see the object")
        return Cloud(points=scan.cloud.points[keep], frame=scan.cloud.frame,
                     viewpoint=np.asarray(viewpoint, float), source=f"{cloud_path}:rescan")

    return rescan


def sidecar_table(cloud_path):
    """The table plane [a, b, c, d] of the input's sidecar, or None."""
    if not sidecar_path(cloud_path).exists():
        return None
    return load_sidecar(cloud_path).table_plane
