"""--skip-existing: an input that is not run again exits as its earlier run did (a JSON whose
status says no grasp is exit 3 again, not a silent success)."""

from __future__ import annotations

import json

from conftest import ROOT

CLOUDS = ROOT / "clouds"


def test_skipped_no_grasp_input_keeps_exit_3(cli, tmp_path):
    # the book seen alone: cshape finds no C-shape (exit 3); the box: grasps (exit 0)
    out = tmp_path / "out"
    inputs = [CLOUDS / "book_notable.pcd", CLOUDS / "golden_box_notable.pcd"]
    first = cli("cshape", *inputs, "-o", out, "--report", tmp_path / "first.json")
    assert first.code == 3, first.stderr
    again = cli("cshape", *inputs, "-o", out, "--skip-existing", "--report", tmp_path / "again.json")
    assert again.code == 3, again.stderr
    assert "2 skipped (up to date)" in again.stderr
    report = json.loads((tmp_path / "again.json").read_text())
    assert [(r["status"], r["exit_code"]) for r in report["inputs"]] == [("skipped", 3), ("skipped", 0)]
    ok_only = cli("cshape", inputs[1], "-o", out / "golden_box_notable.json", "--skip-existing")
    assert ok_only.code == 0, ok_only.stderr
