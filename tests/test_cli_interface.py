"""What OR users expect from the CLI (issue 9): benchmark files read directly, ``convert``,
``compare``, ``--version``, ``--json``, ``-o -``, unwrapped piped output, output paths checked
before any work."""

from __future__ import annotations

import csv
import io
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from taopdp.cli import app

ROOT = Path(__file__).resolve().parents[1]
SIOUX = str(ROOT / "instances" / "sioux.json")
P12B = str(ROOT / "data" / "benchmarks" / "top_chao1996" / "p1.2.b.txt")     # published best 15
runner = CliRunner()


def cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """The console script in a subprocess: stdout and stderr apart, as a shell sees them."""
    code = "import sys; from taopdp.cli import main; sys.argv = ['taopdp', *sys.argv[1:]]; main()"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=cwd,
                          env={**os.environ, "COLUMNS": "80"})


def test_solve_reads_a_chao_file_directly_with_top_as_default():
    res = runner.invoke(app, ["solve", P12B, "-b", "cpsat"])
    assert res.exit_code == 0, res.output
    assert "p1.2.b: top with cpsat" in res.output and "objective: 15 " in res.output


def test_convert_writes_json_that_solves_the_same(tmp_path):
    out = tmp_path / "p.json"
    res = runner.invoke(app, ["convert", P12B, "-o", str(out), "--decay", "40"])
    assert res.exit_code == 0, res.output
    doc = json.loads(out.read_text())
    assert doc["decay"] == 40 and len(doc["uavs"]) == 2
    res = runner.invoke(app, ["solve", str(out), "-f", "top", "-b", "cpsat"])
    assert res.exit_code == 0 and "objective: 15 " in res.output


def test_compare_table_csv_and_json(tmp_path):
    out = tmp_path / "c.csv"
    res = runner.invoke(app, ["compare", P12B, "--formulations", "top,top-dp", "--backends", "cpsat,greedy",
                              "--time-limit", "30", "-o", str(out)])
    assert res.exit_code == 0, res.output
    rows = list(csv.DictReader(io.StringIO(out.read_text())))
    assert [(r["formulation"], r["backend"]) for r in rows] == [
        ("top", "cpsat"), ("top", "greedy"), ("top-dp", "cpsat"), ("top-dp", "greedy")]
    assert float(rows[0]["objective"]) == 15.0 and rows[0]["status"] == "optimal"
    assert all(r["verifier"] == "ok" for r in rows)
    assert float(rows[3]["objective"]) <= float(rows[2]["bound"]) + 1e-9
    proc = cli("compare", P12B, "--formulations", "top", "--backends", "cpsat", "-o", "-")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["format"] == "taopdp-compare" and doc["rows"][0]["objective"] == 15.0


def test_compare_reports_an_unsupported_pair_as_a_row(tmp_path):
    """A term no backend compiles gives one row per backend with the reason, exit 0."""
    from dataclasses import dataclass

    from taopdp.formulations import FORMULATIONS, PAIR_ONCE, Term, compose

    @dataclass(frozen=True)
    class Unknown(Term):
        def describe(self) -> str:
            return "unknown"

    FORMULATIONS["unknown-term"] = lambda: compose("unknown-term", Unknown(), sharing=PAIR_ONCE)
    out = tmp_path / "c.json"
    try:
        res = runner.invoke(app, ["compare", P12B, "--formulations", "top,unknown-term", "--backends",
                                  "cpsat,greedy", "-o", str(out)])
    finally:
        del FORMULATIONS["unknown-term"]
    assert res.exit_code == 0, res.output
    rows = json.loads(out.read_text())["rows"]
    assert [r["status"] for r in rows] == ["optimal", "feasible", "unsupported", "unsupported"]
    assert all("Unknown()" in r["message"] and "backends that can: none" in r["message"] for r in rows[2:])


def test_version():
    import taopdp

    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.output.strip() == f"taopdp {taopdp.__version__}"


@pytest.mark.parametrize("how", [["--json"], ["-o", "-"]])
def test_machine_output_is_only_json_on_stdout(how, tmp_path):
    proc = cli("solve", SIOUX, "-b", "cpsat", *how, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)                    # nothing else on stdout
    assert doc["format"] == "taopdp-result" and abs(doc["objective"] - 19.822474) < 1e-5
    assert "verifier: plan OK" in proc.stderr
    assert not (tmp_path / "-").exists()


def test_piped_output_is_not_wrapped_at_80_columns():
    proc = cli("solve", SIOUX, "-b", "cpsat")
    assert proc.returncode == 0, proc.stderr
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("termination:"))
    assert "solver: cpsat" in line and len(line) > 80


@pytest.mark.parametrize(("option", "make", "message"), [
    ("-o", lambda p: p / "folder", "is a folder; give a file name"),
    ("-o", lambda p: p / "missing" / "deeper" / "r.json", None),
    ("-o", lambda p: p / "file.txt" / "r.json", "is a file, not a folder"),
    ("--export-model", lambda p: p / "folder.lp", "is a folder; give a file name"),
])
def test_bad_output_paths_fail_before_solving(tmp_path, option, make, message):
    (tmp_path / "folder").mkdir()
    (tmp_path / "folder.lp").mkdir()
    (tmp_path / "file.txt").write_text("keep")
    target = make(tmp_path)
    proc = cli("solve", SIOUX, "-b", "highs", "-f", "taop", "--model-variant", "strengthened", option, str(target))
    if message is None:                               # missing folders are created
        assert proc.returncode == 0, proc.stderr
        assert target.exists()
        return
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert message in proc.stderr and option in proc.stderr
    assert "termination" not in proc.stdout            # failed before any work
    assert (tmp_path / "file.txt").read_text() == "keep"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder_is_refused(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    proc = cli("solve", SIOUX, "-b", "cpsat", "-o", str(ro / "r.json"))
    assert proc.returncode == 2 and "not writable" in proc.stderr


@pytest.mark.parametrize(("args", "message"), [
    (["solve", SIOUX, "--threads", "x"], "Invalid value for '--threads'"),
    (["solve"], "Missing argument"),
    (["solvee"], "No such command 'solvee'"),
    (["solve", SIOUX, "--nope"], "No such option: --nope"),
])
def test_click_usage_errors_are_one_line(args, message):
    proc = cli(*args)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("error: ") and message in proc.stderr
