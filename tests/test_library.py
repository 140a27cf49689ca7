"""The instance library (taopdp.library, `taopdp instances`, names in place of instance files) and
the package data it reads (one copy: the checkout's instances/ and data/tntp/SiouxFalls link to it)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from taopdp import library
from taopdp.cli import app
from taopdp.instance import load_instance
from taopdp.presets import sioux_falls, sioux_falls_gv
from taopdp.resources import data_path

ROOT = Path(__file__).resolve().parent.parent
runner = CliRunner()


def test_names_are_the_checkout_instances_and_the_files_are_one_copy():
    """instances/NAME.json in the checkout is the packaged file (a link, or at least the same bytes)."""
    top = sorted(p.stem for p in (ROOT / "instances").glob("*.json"))
    assert library.names() == tuple(top)
    for name in top:
        assert (ROOT / "instances" / f"{name}.json").read_bytes() == library.path(name).read_bytes(), name


def test_checkout_sioux_falls_folder_is_the_packaged_one():
    shipped = data_path("tntp", "SiouxFalls")
    here = ROOT / "data" / "tntp" / "SiouxFalls"
    assert sorted(p.name for p in here.iterdir()) == sorted(p.name for p in shipped.iterdir())
    for p in shipped.iterdir():
        assert (here / p.name).read_bytes() == p.read_bytes(), p.name


def test_checkout_anaheim_files_are_the_packaged_ones():
    """data/tntp/Anaheim holds the importer's node coordinates and the packaged TNTP files."""
    shipped = data_path("tntp", "Anaheim")
    here = ROOT / "data" / "tntp" / "Anaheim"
    for p in shipped.glob("*"):
        if p.name != "SOURCE.md":
            assert (here / p.name).read_bytes() == p.read_bytes(), p.name
    assert (here / "anaheim_nodes.geojson").is_file()


def test_package_data_is_found_inside_the_package():
    assert data_path().resolve() == (Path(library.__file__).parent / "data").resolve()
    assert library.path("sioux").resolve().is_relative_to(data_path().resolve())


def test_load_by_name_matches_the_presets():
    assert library.load("sioux") == sioux_falls()
    assert library.load("sioux-gv") == sioux_falls_gv()


def test_entries_list_sizes_and_descriptions():
    by_name = {e.name: e for e in library.entries()}
    assert set(by_name) == set(library.names())
    sioux = by_name["sioux"]
    assert (sioux.nodes, sioux.edges, sioux.uavs) == (24, 76, 2) and "Sioux Falls" in sioux.description
    assert (by_name["chicago-sketch"].nodes, by_name["chicago-sketch"].edges) == (546, 2176)


def test_resolve_prefers_an_existing_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert library.resolve("sioux") == library.path("sioux")
    Path("sioux").write_text("{}")
    assert library.resolve("sioux") == Path("sioux")
    assert library.resolve(tmp_path / "sioux") == tmp_path / "sioux"


@pytest.mark.parametrize("arg", ["siouxx", "missing.json"])
def test_unknown_name_lists_the_known_ones(tmp_path, monkeypatch, arg):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(library.UnknownInstanceError) as info:
        library.resolve(arg)
    msg = str(info.value)
    assert msg.startswith(f"{arg}: no such file") and "\n" not in msg
    assert all(n in msg for n in library.names())
    with pytest.raises(library.UnknownInstanceError, match="not a shipped instance"):
        library.path(arg)


def test_cli_instances_lists_every_name():
    res = runner.invoke(app, ["instances"], env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert all(n in res.output for n in library.names())
    assert "│ 24 " in res.output and "│ 2176 " in res.output


def test_cli_solve_and_verify_take_a_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["solve", "sioux", "-b", "enum", "-o", "r.json"])
    assert res.exit_code == 0, res.output
    assert json.loads(Path("r.json").read_text())["instance"] == "sioux"
    res = runner.invoke(app, ["verify", "sioux", "r.json"])
    assert res.exit_code == 0, res.output


def test_cli_unknown_name_exits_2_with_one_line(tmp_path):
    env = dict(os.environ, COLUMNS="60", PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-m", "taopdp", "solve", "siouxx"], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path, env=env)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert "Traceback" not in proc.stderr + proc.stdout
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("error: siouxx: no such file") and "sioux-gv" in line


def test_shipped_files_load_from_the_package():
    for name in library.names():
        assert load_instance(library.path(name)).name == name
