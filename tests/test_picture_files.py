"""The picture of a grasp JSON is one library function (grasptool.pictures.files) that
`grasptool show` and `make reproduce-pictures` both call; and no library layer imports the CLI."""

from __future__ import annotations

import ast

from conftest import ROOT
from grasptool.pictures import files as picture_files
from grasptool.reports import pictures

PACKAGE = ROOT / "grasptool"


def test_show_and_the_pictures_report_draw_the_same_png(cli, tmp_path):
    js = tmp_path / "g.json"
    r = cli("cshape", ROOT / "clouds" / "mug_notable.pcd", "-o", js, "--log", tmp_path / "g.mcap")
    assert r.code == 0, r.stderr
    by_cli = tmp_path / "cli.png"
    r = cli("show", js, "-o", by_cli, "--size", 400, "--top-k", 2, "--log", tmp_path / "g.mcap")
    assert r.code == 0, r.stderr
    by_report = tmp_path / "report.png"
    assert pictures._draw(js, by_report, size_px=400, top_k=2, log_path=tmp_path / "g.mcap") is None
    assert by_report.read_bytes() == by_cli.read_bytes()


def test_a_bad_file_is_one_message_not_an_exception(tmp_path):
    bad = tmp_path / "x.json"
    bad.write_text('{"schema": "other/1"}')
    assert "not a grasp or trajectory JSON file" in pictures._draw(bad, tmp_path / "x.png")
    assert picture_files.is_trajectory({"schema": "grasptool.trajectory/1"})


def test_no_library_module_imports_the_command_layer():
    for path in PACKAGE.rglob("*.py"):
        if path.parent.name == "commands" or path.name in ("cli.py", "__main__.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n.startswith(("grasptool.commands", "grasptool.cli")) for n in names), \
                f"{path.relative_to(ROOT)} imports {names}"
