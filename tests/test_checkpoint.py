"""The append-only JSON Lines checkpoint shared by the driver, the experiment cache and the SUMO run."""

from __future__ import annotations

import json

import pytest

from taopdp.checkpoint import Checkpoint, CheckpointError

KEY = {"instance": "abc", "seed": 1}


def test_append_then_replay(tmp_path):
    path = tmp_path / "sub" / "run.checkpoint.jsonl"
    ck = Checkpoint(path, "test-checkpoint", KEY)
    assert ck.replay() == [] and not path.exists()
    sizes = []
    for i in range(3):
        ck.append({"i": i, "t": (1.5, None)})
        sizes.append(path.stat().st_size)
    lines = path.read_text().splitlines()
    assert json.loads(lines[0]) == {"format": "test-checkpoint", "version": 2, "key": KEY}
    assert len(lines) == 4 and sizes == sorted(sizes)
    assert Checkpoint(path, "test-checkpoint", dict(KEY)).replay() == [{"i": i, "t": [1.5, None]} for i in range(3)]


def test_different_key_names_file_and_entries(tmp_path):
    path = tmp_path / "c.jsonl"
    Checkpoint(path, "test-checkpoint", KEY).append({"i": 0})
    with pytest.raises(CheckpointError, match=r"c\.jsonl: checkpoint belongs to a different run \(differs in: seed\)"):
        Checkpoint(path, "test-checkpoint", {**KEY, "seed": 2}).replay()
    with pytest.raises(CheckpointError, match="not a other-checkpoint file"):
        Checkpoint(path, "other-checkpoint", KEY).replay()


@pytest.mark.parametrize("cut", [1, 10, -1])
def test_torn_last_line_is_dropped_and_cut_off(tmp_path, cut):
    path = tmp_path / "c.jsonl"
    ck = Checkpoint(path, "test-checkpoint", KEY)
    for i in range(3):
        ck.append({"i": i, "pad": "x" * 20})
    whole = path.read_bytes()
    last = whole[: -1].rfind(b"\n") + 1
    path.write_bytes(whole[: last + (cut if cut > 0 else len(whole) - last - 1)])  # crash mid-write
    again = Checkpoint(path, "test-checkpoint", KEY)
    assert [r["i"] for r in again.replay()] == [0, 1]
    assert path.read_bytes() == whole[:last]
    again.append({"i": 9})
    assert [r["i"] for r in Checkpoint(path, "test-checkpoint", KEY).replay()] == [0, 1, 9]


def test_torn_header_starts_afresh(tmp_path):
    path = tmp_path / "c.jsonl"
    path.write_bytes(b'{"format": "test-chec')
    ck = Checkpoint(path, "test-checkpoint", KEY)
    assert ck.replay() == [] and path.read_bytes() == b""
    ck.append({"i": 0})
    assert Checkpoint(path, "test-checkpoint", KEY).replay() == [{"i": 0}]


def test_damage_before_the_last_line_is_an_error(tmp_path):
    path = tmp_path / "c.jsonl"
    ck = Checkpoint(path, "test-checkpoint", KEY)
    for i in range(3):
        ck.append({"i": i})
    lines = path.read_text().splitlines(keepends=True)
    path.write_text(lines[0] + "{broken\n" + "".join(lines[2:]))
    with pytest.raises(CheckpointError, match="line 2 is not valid JSON"):
        Checkpoint(path, "test-checkpoint", KEY).replay()


def test_rewritten_layout_of_version_1_is_refused(tmp_path):
    path = tmp_path / "run.checkpoint.json"
    path.write_text(json.dumps({"format": "test-checkpoint", "version": 1, "key": KEY, "flights": []}) + "\n")
    with pytest.raises(CheckpointError, match="layout version 1 is not 2; delete it or pass --fresh"):
        Checkpoint(path, "test-checkpoint", KEY).replay()
