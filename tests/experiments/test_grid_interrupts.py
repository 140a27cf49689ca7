"""Ctrl-C during ``taopdp experiment --workers 2`` (issue 9): clean stop, valid cache, same results.

The terminal sends SIGINT to the whole process group, so each trial starts the grid in its own
session and signals the group (client and Dask worker processes) at a seeded random time (Linux:
the worker processes are found in /proc). The
interrupted grid must exit 130 with the one line ``interrupted`` (no worker traceback, no
``std::bad_function_call``), leave no process of its group behind, and leave a cache of complete
JSON lines; the rerun resumes from the cache and its table equals a clean run's (timings aside).
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from taopdp.experiments.grid import TIMING_COLUMNS

ROOT = Path(__file__).resolve().parents[2]
SIOUX_GV = ROOT / "instances" / "sioux-gv.json"


def _spec(folder: Path, backend: str) -> Path:
    """2 scenarios × 2 policies × 2 coverages (8 runs of 2 flights) on synthetic flows."""
    path = folder / f"tiny-{backend}.toml"
    path.write_text(f'''name = "tiny"
instance = "{SIOUX_GV}"
dataset = "synthetic:11:40"
flights = 2
policies = ["ours", "otop-rv"]
coverages = [0, 50]
seeds = [0]
backends = ["{backend}"]

[scenarios]
count = 2
spacing_min = 60
first_min = 0
''')
    return path


def _command(spec: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "taopdp", "experiment", str(spec), "-o", str(out), "--no-figures", "--quiet",
            *extra]


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}


def _table(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / "results.csv").drop(columns=TIMING_COLUMNS)


def _cache_rows(out: Path) -> int:
    """Rows in the cache, asserting every line is complete JSON (header first)."""
    path = out / "cache" / "runs.jsonl"
    if not path.exists():
        return 0
    data = path.read_bytes()
    assert data.endswith(b"\n"), "torn last line"
    lines = [json.loads(raw) for raw in data.splitlines()]
    assert lines[0]["format"] == "taopdp-grid-cache"
    return len(lines) - 1


def _group_gone(pgid: int, wait: float = 20.0) -> bool:
    """Whether every process of the group has ended (within ``wait`` s)."""
    t_end = time.monotonic() + wait
    while time.monotonic() < t_end:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.2)
    return False


#: Seconds after which ``taopdp`` handles Ctrl-C (interpreter start and ``import taopdp``, with a margin).
STARTUP = 2.0


def _workers_up(pgid: int, n: int = 2, wait: float = 120.0) -> bool:
    """Wait until ``n`` Dask worker processes (multiprocessing spawn children) run in the group."""
    t_end = time.monotonic() + wait
    while time.monotonic() < t_end:
        count = 0
        for stat in Path("/proc").glob("[0-9]*/stat"):
            try:
                fields = stat.read_text().rsplit(")", 1)[1].split()
                cmd = (stat.parent / "cmdline").read_bytes()
            except OSError:
                continue
            count += int(fields[2]) == pgid and b"spawn_main" in cmd
        if count >= n:
            return True
        time.sleep(0.05)
    return False


def interrupt_grid(spec: Path, folder: Path, delay: float) -> tuple[int, str, int]:
    """Ctrl-C (SIGINT to the process group) ``delay`` s after the 2 workers exist (when ``delay`` is
    negative: ``STARTUP - delay`` s after the start, often while the cluster starts); returns
    (exit code, stderr, cached rows)."""
    out = folder / "out"
    proc = subprocess.Popen(_command(spec, out, "--workers", "2"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env(), start_new_session=True)
    if delay >= 0:
        _workers_up(proc.pid)
        time.sleep(delay)
    else:  # after `import taopdp` (a Ctrl-C before it is Python's own, see docs/multi-flight.md)
        time.sleep(STARTUP - delay)
    with contextlib.suppress(ProcessLookupError):  # already finished
        os.killpg(proc.pid, signal.SIGINT)
    _, stderr = proc.communicate(timeout=180)
    assert _group_gone(proc.pid), "a worker process outlived the interrupted grid"
    return proc.returncode, stderr, _cache_rows(out)


def trials(backend: str, n: int, folder: Path, seed: int) -> list[tuple[float, int, int, bool]]:
    """``n`` interrupt/resume trials against a clean (serial) run: (delay, exit code, cached, identical)."""
    spec = _spec(folder, backend)
    t0 = time.perf_counter()
    clean = subprocess.run(_command(spec, folder / "clean", "--serial"), capture_output=True, text=True,
                           env=_env(), timeout=900)
    wall = time.perf_counter() - t0
    assert clean.returncode == 0, clean.stderr
    rng = random.Random(f"{seed}-{backend}")
    out = []
    for i in range(n):
        d = folder / f"trial-{i}"
        d.mkdir()
        delay = rng.uniform(-2.0, 0.5 * wall)  # mostly while the workers run, sometimes during the start
        rc, stderr, cached = interrupt_grid(spec, d, delay)
        if rc == 130:
            assert stderr.strip().splitlines()[-1] == "interrupted", stderr
            assert "Traceback" not in stderr and "bad_function_call" not in stderr, stderr
        else:
            assert rc == 0, stderr
        resumed = subprocess.run(_command(spec, d / "out", "--serial"), capture_output=True, text=True,
                                 env=_env(), timeout=900)  # the cache, not the workers, is what resumes
        assert resumed.returncode == 0, resumed.stderr
        if rc == 130:
            assert f"{cached} from the cache" in resumed.stdout, resumed.stdout
        out.append((delay, rc, cached, _table(d / "out").equals(_table(folder / "clean"))))
    return out


def test_interrupted_grid_enum(tmp_path):
    res = trials("enum", 1, tmp_path, seed=3)
    assert all(same for *_, same in res), res


@pytest.mark.slow
def test_interrupted_grid_cpsat(tmp_path):
    res = trials("cpsat", 3, tmp_path, seed=2026)
    assert all(same for *_, same in res), res
    assert any(rc == 130 for _, rc, _, _ in res), res


def test_failed_runs_exit_1(tmp_path, monkeypatch):
    """A grid with failed runs (here every flight fails: FlightError) exits 1 and names the failures."""
    from typer.testing import CliRunner

    import taopdp.monitoring.driver as driver
    from taopdp.cli import EXIT_VIOLATION, app
    from taopdp.monitoring.errors import FlightError

    def no_plan(*args, **kwargs):
        raise FlightError("flight 0 (leg 0, segment 0): backend 'enum' found no plan")

    monkeypatch.setattr(driver, "run_policy", no_plan)
    res = CliRunner().invoke(app, ["experiment", str(_spec(tmp_path, "enum")), "-o", str(tmp_path / "out"),
                                   "--serial", "--no-figures", "--quiet"])
    assert res.exit_code == EXIT_VIOLATION, res.output
    assert "8 run(s) failed" in res.output


if __name__ == "__main__":  # the figures of the issue note
    import tempfile

    n = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    for name in (sys.argv[2].split(",") if len(sys.argv) > 2 else ["enum", "cpsat"]):
        with tempfile.TemporaryDirectory() as tmp:
            res = trials(name, n, Path(tmp), seed=2026)
        print(f"{name}: {len(res)} trials, {sum(rc == 130 for _, rc, _, _ in res)} interrupted "
              f"(rows cached {[c for _, rc, c, _ in res if rc == 130]}), "
              f"{sum(s for *_, s in res)} identical to the clean run", flush=True)
