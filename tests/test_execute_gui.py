"""`grasptool execute --gui`: the pybullet window, under a virtual X display when there is no
screen (xvfb-run, installed by the system packages), and the clear error without any display."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest
from test_execute_cli import make_box_case


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    d = make_box_case(tmp_path_factory.mktemp("gui"))
    # no hold, no shakes: the window runs in real time, so keep the trials short
    (d / "short.yaml").write_text("hold_time: 0.0\nshake_axes: []\n")
    return d


def _args(case, out, *extra):
    return ["execute", case / "grasps.json", "--object", case / "box.obj", "--protocol", case / "short.yaml",
            "-o", out, *extra]


def test_gui_without_a_display_is_a_clear_error(cli, case):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run([sys.executable, "-m", "grasptool", *map(str, _args(case, case / "gui.json", "--gui"))],
                          capture_output=True, text=True, timeout=120, env=dict(env, CI="true"))
    assert proc.returncode == 2, proc.stderr
    assert "--gui needs a display" in proc.stderr and "xvfb-run" in proc.stderr
    assert not (case / "gui.json").exists()


@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="xvfb-run (package xvfb) is not installed")
def test_gui_gives_the_verdicts_of_direct_mode_and_keeps_stdout_clean(cli, case):
    direct = cli(*_args(case, case / "direct.json"))
    assert direct.code == 0, direct.stderr
    cmd = ["xvfb-run", "-a", "-s", "-screen 0 640x480x24", sys.executable, "-m", "grasptool",
           *map(str, _args(case, case / "gui.json", "--gui"))]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, env=dict(os.environ, CI="true"))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""  # the GL driver's and the GUI threads' lines do not land on stdout
    gui = json.loads((case / "gui.json").read_text())["trials"]
    ref = json.loads((case / "direct.json").read_text())["trials"]
    # the window only paces the same physics steps: same verdicts, same motion
    assert [(t["success"], t["reason"]) for t in gui] == [(True, None), (False, "missed")]
    assert [(t["success"], t["reason"]) for t in gui] == [(t["success"], t["reason"]) for t in ref]
    for a, b in zip(gui, ref):
        assert a["slip_distance"] == pytest.approx(b["slip_distance"], abs=1e-6)
        assert a["object_lift"] == pytest.approx(b["object_lift"], abs=1e-6)
