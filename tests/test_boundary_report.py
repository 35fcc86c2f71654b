"""The chapter-4 examples report: real runs on a corpus cloud and a stand-in, in Markdown."""

from __future__ import annotations

from pathlib import Path

from grasptool.reports.ch4_examples import EXAMPLES, markdown, run

ROOT = Path(__file__).resolve().parent.parent


def test_examples_cover_the_thesis_figures():
    figs = {(e.figure, e.name) for e in EXAMPLES}
    for name in ("teddy_bear", "electric_drill", "pistol", "spray_bottle", "pan"):
        assert ("Fig 4.18", name) in figs
    for name in ("electric_drill", "spray_bottle", "hammer", "pan", "juice_box"):
        assert ("Fig 4.20", name) in figs


def test_report_rows_and_markdown(tmp_path):
    rows = run(ROOT / "clouds", tmp_path, repeat=1, pictures=True, only=["l_plate", "hammer"],
               grippers=("pr2",))
    by = {r["object"]: r for r in rows}
    assert set(by) == {"l_plate", "hammer"}
    assert by["l_plate"]["source"].startswith("corpus") and by["hammer"]["source"].startswith("stand-in")
    for r in rows:
        assert r["status"] == "ok" and r["width"] <= 0.09 and r["time_s"] < 1.0
        assert r["collision_free"] is True
    assert (tmp_path / "ch4" / "hammer_pr2.png").stat().st_size > 1000
    md = markdown(rows)
    assert md.count("\n| Fig 4.20 | hammer |") == 1 and "| issue 4 | l_plate |" in md
