"""pca grasps checked independently against the true mesh (grasping/quality.py): within the
opening, no collision of palm and fingers with the object or the table, antipodal per μ."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasptool.cloud import Cloud
from grasptool.grasping.pca import load_config, merge_clouds, plan
from grasptool.grasping.quality import MUS, MeshChecker
from grasptool.grasp_types import load_gripper


def _on_table(mesh):
    """Stand the mesh on a table at z = 0; returns (mesh, table plane)."""
    mesh = mesh.copy()
    mesh.apply_translation([0, 0, -mesh.bounds[0, 2]])
    return mesh, np.array([0, 0, 1.0, 0.0])


def _view(mesh, vp, n=30000, seed=0):
    vp = np.asarray(vp, float)
    pts, face = trimesh.sample.sample_surface(mesh, n, seed=seed)
    keep = np.einsum("ij,ij->i", mesh.face_normals[face], vp - pts) > 0
    keep &= pts[:, 2] > 0.003  # what a table-removal step leaves
    return Cloud(points=pts[keep], viewpoint=vp, frame="world")


def _frustum():
    cyl = trimesh.creation.cylinder(radius=1.0, height=0.2, sections=128)
    v = cyl.vertices.copy()
    v[:, :2] *= (0.03 - 0.06 * v[:, 2])[:, None]
    return trimesh.Trimesh(v, cyl.faces)


def _lying_cylinder():
    cyl = trimesh.creation.cylinder(radius=0.035, height=0.22, sections=96)
    cyl.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
    return cyl


CASES = {
    # name: (mesh, viewpoint, gripper, smallest μ expected to hold)
    "box_lying": (trimesh.creation.box([0.20, 0.05, 0.04]), [0.0, 0.0, 0.6], "pr2", 0.2),
    "cylinder_standing": (trimesh.creation.cylinder(radius=0.03, height=0.20, sections=96),
                          [0.5, 0.1, 0.35], "lacquey_fetch", 0.2),
    "cylinder_lying": (_lying_cylinder(), [0.1, -0.3, 0.5], "pr2", 0.2),
    "frustum": (_frustum(), [0.55, 0.0, 0.25], "robotiq_2f85", 0.4),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_best_grasps_are_collision_free_and_antipodal(name):
    mesh, vp, grip_name, mu = CASES[name]
    mesh, table = _on_table(mesh)
    gripper = load_gripper(grip_name)
    res = plan(_view(mesh, vp), gripper, load_config(), table_plane=table, all_candidates=True)
    assert res.status == "ok", res.reason
    checker = MeshChecker(mesh, table_plane=table)
    for g in res.grasps:  # every accepted candidate, not only the best
        assert gripper.min_opening <= g.width <= gripper.max_opening
        col = checker.collision(g, gripper)
        assert col.free, (name, col)
        anti = checker.antipodal(g)
        assert anti.ok[mu], (name, anti)


def test_two_camera_grasp_is_collision_free_and_antipodal():
    mesh, table = _on_table(trimesh.creation.cylinder(radius=0.03, height=0.2, sections=96))
    gripper = load_gripper("pr2")
    hand, head = np.array([0.5, 0.0, 0.25]), np.array([0.0, 0.6, 0.7])
    big, vps = merge_clouds([_view(mesh, hand, 15000, 1), _view(mesh, head, 15000, 2)])
    res = plan(big, gripper, load_config(), viewpoints=vps, table_plane=table)
    assert res.status == "ok", res.reason
    checker = MeshChecker(mesh, table_plane=table)
    g = res.grasps[0]
    assert checker.collision(g, gripper).free
    assert checker.antipodal(g).ok[0.2]


def test_without_the_table_plane_the_low_grasps_would_hit_it():
    mesh, table = _on_table(_frustum())
    gripper = load_gripper("robotiq_2f85")
    cloud = _view(mesh, [0.55, 0.0, 0.25])
    blind = plan(cloud, gripper, load_config(), all_candidates=True)
    aware = plan(cloud, gripper, load_config(), all_candidates=True, table_plane=table)
    checker = MeshChecker(mesh, table_plane=table)
    assert any(checker.collision(g, gripper).below_table > 0 for g in blind.grasps)
    assert all(checker.collision(g, gripper).below_table == 0 for g in aware.grasps)
    assert aware.extra["rejected"].get("gripper_below_table", 0) > 0


CORPUS = Path(__file__).resolve().parent.parent / "clouds"


def test_corpus_single_views_collision_free_and_mostly_antipodal():
    """Rendered single views with sensor noise and grazing dropout (the corpus): the best five
    grasps never collide with the true mesh or the table; antipodal fraction per μ is
    reported and, at μ = 0.6, at least 0.6 over these objects (the seen width and depth are
    short of the true ones where the sensor lost the grazing points)."""
    from grasptool.io.clouds import read_cloud
    from grasptool.io.meshes import load_sidecar

    gripper = load_gripper("lacquey_fetch")
    ok = {mu: 0 for mu in MUS}
    total = 0
    for name in ("spray_bottle", "mug", "water_bottle", "vase", "golden_cylinder"):
        path = CORPUS / f"{name}_table.pcd"
        gt = load_sidecar(path)
        cloud = read_cloud(path).select(gt.labels > 0)
        res = plan(cloud, gripper, load_config(), table_plane=gt.table_plane)
        assert res.status == "ok", (name, res.reason)
        checker = MeshChecker(gt.mesh(), table_plane=gt.table_plane)
        for g in res.grasps[:5]:
            assert checker.collision(g, gripper).free, name
            anti = checker.antipodal(g)
            total += 1
            for mu in MUS:
                ok[mu] += anti.ok[mu]
    fraction = {mu: ok[mu] / total for mu in MUS}
    print("antipodal fraction per mu:", fraction)
    assert fraction[0.6] >= 0.6
    assert all(fraction[a] <= fraction[b] for a, b in zip(MUS, MUS[1:]))


def test_swinging_fingers_go_in_past_the_grasp_and_still_clear_the_table():
    """The under-actuated hand goes in Gripper.tip_lead(width) past a grasp pose so that its
    tips close where the grasp says. On a 2 cm slab every side grasp at mid-height would take the
    open tips below the table: pca finds them with parallel jaws of the same size (no lead) and
    drops them all for the swinging fingers (3 cm objects' side grasps met the table on the
    approach when only the pose was checked)."""
    from grasptool.grasp_types import Grasp

    mesh, table = _on_table(trimesh.creation.box([0.14, 0.035, 0.02]))
    fetch = load_gripper("lacquey_fetch")
    jaws = fetch.model_copy(update={"kind": "parallel"})
    cloud = _view(mesh, [0.05, 0.0, 0.6])
    flat = plan(cloud, jaws, load_config(), all_candidates=True, table_plane=table)
    assert flat.grasps, flat.reason
    for g in flat.grasps:
        lead = float(fetch.tip_lead(g.width))
        assert lead > 0.005
        deep = Grasp(g.position + g.approach * lead, g.quaternion, g.width, g.score)
        assert deep.lowest_on_approach(fetch, table, 0.10) < 0
    swing = plan(cloud, fetch, load_config(), all_candidates=True, table_plane=table)
    assert not swing.grasps and "gripper_below_table" in swing.reason
