"""Independent checks of boundary grasps against the ground-truth meshes the clouds were
scanned from (grasptool.grasping.quality): within the opening, no collision of the open and
closed gripper with the mesh or the table, antipodal contacts per friction coefficient μ."""

from __future__ import annotations

from pathlib import Path

import pytest

from grasptool.grasping.boundary import load_config, plan
from grasptool.grasping.quality import MeshChecker, antipodal
from grasptool.grasp_types import load_gripper
from grasptool.io.clouds import read_cloud
from grasptool.io.meshes import load_sidecar

from test_boundary_scenes import cylinder_lying, l_plate, plate, scan_from_above

# shape -> (mesh builder, smallest μ at which the best grasps must be antipodal)
CASES = {
    "plate": (lambda: plate((0.20, 0.08, 0.02), 20.0), 0.2),
    "l_plate": (lambda: l_plate()[0], 0.2),
    # Seen from above, the half cylinder's main plane tilts a little towards the camera.
    "cylinder_lying": (lambda: cylinder_lying(0.03, 0.20, -30.0), 0.6),
}


@pytest.mark.parametrize("gripper", ["lacquey_fetch", "pr2"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_best_grasps_pass_the_independent_checks(case, gripper):
    build, mu = CASES[case]
    mesh = build()
    g = load_gripper(gripper)
    res = plan(scan_from_above(mesh), g, load_config())
    assert res.status == "ok", res.reason
    checker = MeshChecker(mesh, table_plane=[0.0, 0.0, 1.0, 0.0])
    for grasp in res.grasps[:3]:
        assert g.min_opening <= grasp.width <= g.max_opening
        col = checker.collision(grasp, g)
        assert col.free, col.by_box
        anti = antipodal(grasp, mesh)
        assert anti.reason is None, anti.reason
        assert anti.ok[mu], anti.angles


CORPUS = Path(__file__).resolve().parent.parent / "clouds"


@pytest.mark.parametrize("gripper", ["lacquey_fetch", "pr2"])
@pytest.mark.parametrize("name", ["teddy_bear", "table_tennis_racket"])
def test_corpus_flat_objects(name, gripper):
    """The thesis's walk-through object (Fig 4.3) and the racket, from the corpus's single view:
    a grasp within the opening whose open and closed gripper misses the true mesh and table."""
    path = CORPUS / f"{name}_notable.pcd"
    gt = load_sidecar(path)
    g = load_gripper(gripper)
    res = plan(read_cloud(path), g, load_config())
    assert res.status == "ok", res.reason
    best = res.grasps[0]
    assert g.min_opening <= best.width <= g.max_opening
    assert best.metrics["feasible"] and best.metrics["operable"]
    col = MeshChecker(gt.mesh(), table_plane=[0.0, 0.0, 1.0, 0.0]).collision(best, g)
    assert col.free, col.by_box
