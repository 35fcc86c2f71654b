"""Shared fixtures: run the real CLI in a subprocess (exit codes and stderr as a user sees them)."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parent.parent

# Under CI every property test draws the same examples on every run, so a red run is the code's,
# not the draw's, and it can be repeated; runs on a developer's machine keep drawing new ones,
# which is where counterexamples are found (the LCCP step in test_segment_methods was). A test's
# own @settings still set its example count.
settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
    settings.load_profile("ci")


@dataclass
class CliResult:
    code: int
    stdout: str
    stderr: str


def run_grasptool(*args, cwd=None, timeout=300, env=None) -> CliResult:
    full_env = dict(os.environ, CI="true", **(env or {}))
    full_env.pop("GRASPTOOL_DEBUG", None)
    proc = subprocess.run([sys.executable, "-m", "grasptool", *map(str, args)], cwd=cwd or ROOT,
                          capture_output=True, text=True, timeout=timeout, env=full_env)
    return CliResult(proc.returncode, proc.stdout, proc.stderr)


@pytest.fixture
def cli():
    """`cli("segment", path, "-o", out)` -> CliResult(code, stdout, stderr)."""
    return run_grasptool


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT
