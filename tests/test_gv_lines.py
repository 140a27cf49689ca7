"""GV lines for any instance (``taopdp import-tntp --gv-lines``): the shipped fleet instances are
this function's output, the rules hold, bad requests are one-line errors."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest
from cli_helpers import taopdp

from taopdp.errors import InstanceError
from taopdp.importers import gv_lines
from taopdp.importers.gv_lines import LEG, with_gv_lines
from taopdp.instance import load_instance
from taopdp.library import resolve

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def anaheim():
    return load_instance(resolve("anaheim"))


@pytest.mark.parametrize("matrix", [True, False])
def test_the_shipped_anaheim_lines_are_its_output(anaheim, matrix, monkeypatch):
    if not matrix:   # rows and columns of the stops only, as on a large network
        monkeypatch.setattr(gv_lines, "MATRIX_VERTICES", 0)
    shipped = load_instance(resolve("anaheim-gv-c1800"))
    got = with_gv_lines(replace(anaheim, decay=1800.0), 2, 0)
    assert got.gv_schedules == shipped.gv_schedules and got.uavs == shipped.uavs


def test_lines_follow_the_rules(anaheim):
    from taopdp.graph import shortest_lengths

    inst = with_gv_lines(anaheim, 3, seed=7, name="x")
    assert inst.name == "x" and len(inst.uavs) == 6 and len(inst.gv_schedules) == 6
    ids, d = shortest_lengths(inst.network)
    pos = {v: k for k, v in enumerate(ids)}
    reach = anaheim.uavs[0].budget * anaheim.uavs[0].speed
    for first, second in zip(inst.gv_schedules[::2], inst.gv_schedules[1::2], strict=True):
        a, b, c, e = first.cycle
        assert second.cycle == (c, b, a, e)                       # the same loop, the other way
        for x, y in zip(first.cycle, first.cycle[1:] + first.cycle[:1], strict=True):
            for u, v in ((x, y), (y, x)):
                assert LEG[0] * reach <= d[pos[u], pos[v]] <= LEG[1] * reach
    for u, g in zip(inst.uavs, inst.gv_schedules, strict=True):
        assert (u.start, u.end) == g.cycle[:2] and g.period == u.budget


def test_bad_requests_are_named(anaheim):
    with pytest.raises(InstanceError, match="gv_lines: must be an integer >= 1, got 0"):
        with_gv_lines(anaheim, 0)
    small = replace(anaheim, uavs=tuple(replace(u, budget=1e5) for u in anaheim.uavs))   # range 1,667 km
    with pytest.raises(InstanceError, match="no loop of four stops .* give a smaller budget"):
        with_gv_lines(small, 1)


def test_import_tntp_with_gv_lines(tmp_path, capsys):
    out = tmp_path / "chicago.json"
    folder = str(ROOT / "data" / "tntp" / "Chicago-Sketch")
    code, _, err = taopdp(["import-tntp", folder, "--gv-lines", "1", "-o", str(out)], capsys)
    assert code == 0, err
    doc = json.loads(out.read_text())
    assert len(doc["uavs"]) == 2 and len(doc["gv_schedules"]) == 2
    assert "taopdp import-tntp --gv-lines 1 --gv-seed 0" in doc["description"]
    code, _, err = taopdp(["import-tntp", folder, "--gv-lines", "1", "--uavs", "1:2", "-o", str(tmp_path / "x.json")],
                          capsys)
    assert code == 2 and err.strip().startswith("error:") and "drop --uavs" in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x.json").exists()
