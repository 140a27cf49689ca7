"""Output paths are checked before any work starts (issue 9): every command that writes refuses a
path it cannot write, in one line ``error: OPTION: PATH ...``, exit 2, before reading its inputs.

Every case below gives inputs that would fail *later* (a missing dataset, instance or folder), so
an error about the output path also shows that the path was checked first. Read-only folders are
tried only when the tests do not run as root (root may write anywhere).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from cli_helpers import taopdp

from taopdp.cli import EXIT_BAD_INPUT

ROOT = Path(__file__).resolve().parents[1]
STATIC = str(ROOT / "experiments" / "static.toml")
MISSING = "/nonexistent/none.npz"


# command line with {} where the output path goes, and the option named in the message
FILE_OUTPUTS = {
    "run -o": (["run", "sioux-gv", "--dataset", MISSING, "-o", "{}"], "--output"),
    "calibrate -o": (["calibrate", MISSING, "-o", "{}"], "--output"),
    "calibrate --plot": (["calibrate", MISSING, "-o", "{ok}", "--plot", "{}"], "--plot"),
    "import-tntp -o": (["import-tntp", "/nonexistent-folder", "-o", "{}"], "--output"),
    "simulate run -o": (["simulate", "run", "no-such-instance", "--hours", "1", "-o", "{}"], "--output"),
    "simulate provenance -o": (["simulate", "provenance", MISSING, "-o", "{}"], "--output"),
    "solve -o": (["solve", "no-such-instance", "-o", "{}"], "--output"),
    "solve --plot": (["solve", "no-such-instance", "--plot", "{}"], "--plot"),
}
FOLDER_OUTPUTS = {
    "mfd -o": (["mfd", "--dataset", MISSING, "-o", "{}"], "--output"),
    "experiment -o": (["experiment", STATIC, "--dataset", MISSING, "-o", "{}"], "--output"),
    "experiment --cache": (["experiment", STATIC, "--dataset", MISSING, "-o", "{ok}", "--cache", "{}"], "--cache"),
    "simulate build-network -o": (["simulate", "build-network", "no-such-instance", "-o", "{}"], "--output"),
    "simulate run --workdir": (["simulate", "run", "no-such-instance", "--hours", "1", "-o", "{ok}.npz",
                                "--workdir", "{}"], "--workdir"),
}
#: '-' (standard output) where a command writes several files or a folder
NO_STDOUT = ["run -o", "calibrate --plot", "simulate run -o", "mfd -o", "experiment -o", "experiment --cache",
             "simulate build-network -o"]


def _argv(template: list[str], bad: str, ok: Path) -> list[str]:
    return [a.replace("{ok}", str(ok)).replace("{}", bad) for a in template]


def _one_line_error(code: int, err: str, option: str, path: str) -> str:
    lines = [x for x in err.strip().splitlines() if x.strip()]
    assert code == EXIT_BAD_INPUT, err
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("error: ") and option in line and path in line, line
    assert "Traceback" not in err
    return line


@pytest.fixture
def places(tmp_path):
    folder = tmp_path / "a-folder"
    folder.mkdir()
    (folder / "inside.txt").write_text("x")
    a_file = tmp_path / "a-file.json"
    a_file.write_text('{"keep": 1}\n')
    return {"folder": folder, "file": a_file, "under-file": a_file / "sub" / "x.json", "ok": tmp_path / "ok"}


@pytest.mark.parametrize("case", sorted(FILE_OUTPUTS))
@pytest.mark.parametrize("kind", ["folder", "under-file"])
def test_file_output_refused_before_work(case, kind, places, capsys):
    template, option = FILE_OUTPUTS[case]
    bad = str(places[kind])
    code, _, err = taopdp(_argv(template, bad, places["ok"]), capsys)
    _one_line_error(code, err, option, bad)
    assert places["file"].read_text() == '{"keep": 1}\n'           # nothing touched
    assert sorted(p.name for p in places["folder"].iterdir()) == ["inside.txt"]


@pytest.mark.parametrize("case", sorted(FOLDER_OUTPUTS))
@pytest.mark.parametrize("kind", ["file", "under-file"])
def test_folder_output_refused_before_work(case, kind, places, capsys):
    template, option = FOLDER_OUTPUTS[case]
    bad = str(places[kind])
    code, _, err = taopdp(_argv(template, bad, places["ok"]), capsys)
    _one_line_error(code, err, option, bad)
    assert places["file"].read_text() == '{"keep": 1}\n'


@pytest.mark.parametrize("case", NO_STDOUT)
def test_dash_refused_where_stdout_makes_no_sense(case, places, capsys):
    template, option = {**FILE_OUTPUTS, **FOLDER_OUTPUTS}[case]
    code, _, err = taopdp(_argv(template, "-", places["ok"]), capsys)
    line = _one_line_error(code, err, option, "-")
    assert "standard output" in line
    assert not Path("-").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
@pytest.mark.parametrize("case", sorted(FILE_OUTPUTS))
def test_read_only_folder_refused(case, tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        template, option = FILE_OUTPUTS[case]
        code, _, err = taopdp(_argv(template, str(ro / "x.json"), tmp_path / "ok"), capsys)
        _one_line_error(code, err, option, str(ro))
    finally:
        ro.chmod(0o700)


def test_mfd_refuses_before_its_policies_run(monkeypatch, places, capsys):
    import taopdp.analysis.mfd as mfd

    def boom(*a, **k):
        raise AssertionError("the policies ran before the output path was checked")

    monkeypatch.setattr(mfd, "run_mfd_study", boom)
    code, _, err = taopdp(["mfd", "--dataset", "synthetic:1:60", "--flights", "1", "-o", str(places["file"])],
                          capsys)
    _one_line_error(code, err, "--output", str(places["file"]))


def test_stdout_where_one_json_file_is_written(tmp_path, capsys, monkeypatch):
    """``-o -`` writes the one JSON file to standard output (messages go to standard error)."""
    monkeypatch.chdir(tmp_path)
    code, out, err = taopdp(["calibrate", "synthetic:1:30", "--instance", "sioux-gv", "--reps", "1",
                             "--sizes", "1-10", "-o", "-"], capsys)
    assert code == 0, err
    doc = json.loads(out)
    assert doc["format"] == "taopdp-curve" and "curve written to -" in err
    assert list(tmp_path.iterdir()) == []                      # no file named '-', no PNG
    tntp = ROOT / "data" / "tntp" / "SiouxFalls"
    if tntp.is_dir():
        code, out, err = taopdp(["import-tntp", str(tntp), "-o", "-"], capsys)
        assert code == 0, err
        assert json.loads(out)["network"]["nodes"] and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("case", sorted(FILE_OUTPUTS) + sorted(FOLDER_OUTPUTS))
def test_read_only_folder_refused_whoever_runs(case, tmp_path, capsys, monkeypatch):
    """As the test above, for root too: the folder is made to look read-only (``os.access``)."""
    import taopdp.output_paths as op

    ro = tmp_path / "ro"
    ro.mkdir()
    real = os.access
    monkeypatch.setattr(op.os, "access", lambda p, mode: False if Path(p) == ro else real(p, mode))
    template, option = {**FILE_OUTPUTS, **FOLDER_OUTPUTS}[case]
    target = str(ro / ("x.json" if case in FILE_OUTPUTS else "out"))
    code, _, err = taopdp(_argv(template, target, tmp_path / "ok"), capsys)
    line = _one_line_error(code, err, option, str(ro))
    assert "not writable" in line
    assert list(ro.iterdir()) == []
