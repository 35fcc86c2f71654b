"""Real-sensor analogues of Tables 3.2 and 6.6: the bundled real clouds are the files their READMEs
name, the cloud-based grasp checks judge known geometry right, and the pipeline (segment or
labels -> scene context -> pca and cshape) grasps real objects of the PCL, GPD and mOSD clouds."""

import hashlib
import re
from pathlib import Path

import numpy as np
import pytest

from grasptool.grasp_types import Grasp, load_gripper
from grasptool.reports import real_experiments as rx

ROOT = Path(__file__).resolve().parent.parent
REAL = ROOT / "clouds" / "real"


@pytest.mark.parametrize("folder", ["pcl_test", "gpd"])
def test_bundled_clouds_match_their_readme(folder):
    readme = (REAL / folder / "README.md").read_text()
    listed = re.findall(r"^([0-9a-f]{64})  (\S+)$", readme, re.M)
    assert listed
    for digest, name in listed:
        assert hashlib.sha256((REAL / folder / name).read_bytes()).hexdigest() == digest, name
    assert "Licence" in readme and "https://github.com/" in readme


def _cylinder(radius=0.03, height=0.12, n=4000, seed=0):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 2 * np.pi, n)
    z = rng.uniform(0, height, n)
    return np.column_stack([radius * np.cos(a), radius * np.sin(a), z])


def test_checks_on_known_geometry():
    gripper = load_gripper("lacquey_fetch")
    pts = _cylinder()
    plane = np.array([0.0, 0.0, 1.0, 0.0])
    # closing along x, approach along +y (horizontal), at mid-height: the can sits between the pads
    side = Grasp.from_axes([0, 0, 0.06], [1, 0, 0], [0, 1, 0], 0.063, 1.0)
    ok = rx.grasp_checks(side, gripper, pts, plane)
    assert ok["encloses"] and ok["points_between"] > 100 and not any(ok["points_in_gripper"].values())
    assert ok["clears_table"] and ok["table_clearance_mm"] > 0
    # moved sideways by the can's radius plus half the opening: a finger goes through the can
    off = Grasp.from_axes([gripper.max_opening / 2 + 0.01, 0, 0.06], [1, 0, 0], [0, 1, 0], 0.063, 1.0)
    assert not rx.grasp_checks(off, gripper, pts, plane)["encloses"]
    # at the can's foot the open fingers reach below the table
    low = Grasp.from_axes([0, 0, 0.005], [1, 0, 0], [0, 1, 0], 0.063, 1.0)
    assert not rx.grasp_checks(low, gripper, pts, plane)["clears_table"]


@pytest.fixture(scope="module")
def rows():
    names = {"gpd_krylon", "pcl_clorox_bottle", "mosd_learn44_3"}
    objects = [o for o in rx.OBJECTS if o.name in names]
    assert len(objects) == 3
    return {r["object"]: r for r in rx.run(REAL, "lacquey_fetch", trials=2, repeat=1, objects=objects)}


def test_real_objects_are_grasped_and_checked(rows):
    for name, r in rows.items():
        assert r["points"] > 1000, name
        assert r["scene"]["table"] is not None and r["scene"]["sources"]["table"] in ("segment", "given")
        c = r["cshape"]
        assert c["status"] == "ok" and c["found_first"] == "2/2", name
        assert c["encloses"] and c["clears_table"], (name, c)
        assert c["width_mm"] <= 115.0
    can = rows["gpd_krylon"]["pca"]  # a straight-sided can: parallel sides, level contacts
    assert can["status"] == "ok" and can["xoy_rad"] < 0.05 and can["xoz_mm"] < 5.0 and can["encloses"]


def test_tables_carry_the_thesis_numbers_of_the_nearest_kind(rows, tmp_path):
    rs = list(rows.values())
    md66 = rx.markdown_6_6(rs, "lacquey_fetch", tmp_path, 2)
    md32 = rx.markdown_3_2(rs, "lacquey_fetch", tmp_path)
    assert "| Krylon spray can | can |" in md66 and "| Spray can | 7127 | 0.91 |" in md66
    assert "| Beer bottle | 0.017 | 0.363 |" in md32
    flat = rx._flat(rows["gpd_krylon"], "cshape")
    assert flat["thesis_time_s"] == 0.91 and flat["time_first_s"] > 0
