"""The built wheel works outside the checkout: package data, the instance library, the console script.

Builds a wheel from a copy of the package files (no build isolation, no index: offline), installs it
without dependencies into a fresh virtual environment that sees this environment's packages
through a ``.pth`` file (plain path lines add a directory without running its ``.pth`` files, so
the editable install of the checkout stays invisible), and runs ``taopdp`` from a temporary
directory.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = 300


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    proc = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=TIMEOUT)
    assert proc.returncode == 0, (args, proc.stdout, proc.stderr)
    return proc


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """``bin`` folder of a fresh virtual environment with the wheel installed."""
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "taopdp", src / "taopdp", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    dist = base / "dist"
    _run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "--no-build-isolation", "--no-index",
          "-q", "-w", str(dist)], base)
    (wheel,) = dist.glob("taopdp-*.whl")
    venv = base / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], base)
    py = venv / "bin" / "python"
    purelib = Path(_run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                        base).stdout.strip())
    here = dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib"))      # this environment's
    (purelib / "taopdp-test-deps.pth").write_text("".join(f"{d}\n" for d in here))
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-deps", "--no-index", str(wheel)],
         base)
    return venv / "bin"


def test_installed_package_is_the_wheel(installed, tmp_path):
    out = _run([str(installed / "python"), "-c", "import taopdp; print(taopdp.__file__)"], tmp_path).stdout
    assert Path(out.strip()).is_relative_to(installed.parent)


def test_solve_a_shipped_instance_by_name(installed, tmp_path):
    _run([str(installed / "taopdp"), "solve", "sioux", "-b", "enum", "-o", "r.json"], tmp_path)
    assert json.loads((tmp_path / "r.json").read_text())["status"] == "optimal"
    _run([str(installed / "taopdp"), "verify", "sioux", "r.json"], tmp_path)
    listing = _run([str(installed / "taopdp"), "instances"], tmp_path).stdout
    assert "sioux-gv" in listing and "chicago-sketch" in listing


def test_import_tntp_folder(installed, tmp_path):
    """import-tntp on a copy of a TNTP folder reproduces the shipped instance byte for byte."""
    folder = shutil.copytree(ROOT / "data" / "tntp" / "Berlin-Friedrichshain", tmp_path / "berlin")
    _run([str(installed / "taopdp"), "import-tntp", str(folder), "--name", "berlin-friedrichshain",
          "-o", "b.json"], tmp_path)
    assert (tmp_path / "b.json").read_text() == (ROOT / "instances" / "berlin-friedrichshain.json").read_text()
