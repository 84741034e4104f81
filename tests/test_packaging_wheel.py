"""The built wheel ships the type marker, the benchmark suites with their shared settings
and the MIT license that pyproject.toml names."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_wheel_ships_py_typed_the_suites_and_the_license(tmp_path):
    # Build from a copy, so that the build's egg-info and build/ stay out of the checkout.
    project = tmp_path / "project"
    project.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, project / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    shutil.copytree(ROOT / "src", project / "src", ignore=ignore)
    pip_wheel = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation"]
    subprocess.run(
        [*pip_wheel, "-q", "--wheel-dir", str(tmp_path / "dist"), str(project)],
        check=True,
        capture_output=True,
        text=True,
    )
    (wheel,) = (tmp_path / "dist").glob("polyrl-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
        (metadata,) = (n for n in names if n.endswith(".dist-info/METADATA"))
        headers = zf.read(metadata).decode().split("\n\n", 1)[0].splitlines()
        (license_file,) = (n for n in names if n.endswith(".dist-info/licenses/LICENSE"))
        license_text = zf.read(license_file).decode()
    assert "polyrl/py.typed" in names
    assert "polyrl/atomic.py" in names and "polyrl/envs/maze.py" in names
    suites = {f"polyrl/experiments/suite_files/{s}.toml" for s in ("dense", "sparse", "navigation")}
    assert suites <= names
    # the settings files that suites include, without which their budgets cannot load
    settings = ROOT / "src/polyrl/experiments/suite_files/settings"
    shared = {f"polyrl/experiments/suite_files/settings/{p.name}" for p in settings.glob("*.toml")}
    assert shared and shared <= names
    assert "License-Expression: MIT" in headers
    assert license_text.startswith("MIT License")
    assert "Copyright (c) 2026 The polyrl authors" in license_text
