"""Interrupts never change results (issue 9): ``taopdp run`` stopped by SIGINT, then resumed.

Each trial starts ``taopdp run`` in a subprocess, sends SIGINT after a seeded random delay, checks
the interrupted process (exit 130, the one line ``interrupted``, no traceback, no ``run.json``, a
checkpoint whose every line is a complete JSON record of a finished flight), reruns the same
command without interrupt and compares ``run.json`` without timings
(:meth:`~taopdp.monitoring.records.RunResult.comparable`) with a clean uninterrupted run.

The normal suite runs a few trials per backend; ``test_interrupt_resume_many`` (slow) runs more.
``python tests/monitoring/test_run_interrupts.py [TRIALS]`` prints the counts per backend.
"""

from __future__ import annotations

import dataclasses
import json
import os
import random
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from taopdp.backends.enumeration import EnumBackend
from taopdp.monitoring.driver import run_policy
from taopdp.monitoring.errors import FlightError
from taopdp.plan import TerminationCondition

ROOT = Path(__file__).resolve().parents[2]
INSTANCE = ROOT / "instances" / "sioux-gv.json"
DATASET = ROOT / "instances" / "groundtruth" / "sioux-static-100h.npz"
TAOPDP = [sys.executable, "-m", "taopdp"]

#: backend -> (flights, extra options); HiGHS on the strengthened model (~2 s a flight).
CASES = {
    # enough flights that the clean run outlasts the start-up window on an idle machine (10 enum
    # flights finished within it, so no trial was interrupted)
    "enum": (120, []),
    "cpsat": (3, []),
    "greedy": (3, []),
    "highs": (2, ["--model-variant", "strengthened"]),
}
#: SIGINT is sent at least this long after the start (s), and after the measured ``import taopdp``.
STARTUP = 1.0


def _command(backend: str, out: Path) -> list[str]:
    flights, extra = CASES[backend]
    return [*TAOPDP, "run", str(INSTANCE), "--dataset", str(DATASET), "--flights", str(flights),
            "-b", backend, "-o", str(out), "--no-plots", "--quiet", *extra]


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}


def comparable(run_json: Path) -> dict:
    """``run.json`` without timings (what must be equal for equal inputs)."""
    d = json.loads(run_json.read_text())
    d.pop("summary")
    for f in d["flights"]:
        f["solver"] = {k: v for k, v in f["solver"].items() if k != "wall_time"}
    return d


def checkpoint_records(path: Path) -> list[dict]:
    """The records of a checkpoint, asserting every line is complete JSON (header first)."""
    if not path.exists():
        return []
    data = path.read_bytes()
    assert data == b"" or data.endswith(b"\n"), f"{path}: torn last line"
    lines = [json.loads(raw) for raw in data.splitlines()]
    if not lines:
        return []
    assert lines[0]["format"] == "taopdp-run-checkpoint"
    return lines[1:]


@dataclass
class Trial:
    backend: str
    delay: float
    returncode: int
    stderr: str
    recorded: int  # flights in the checkpoint after the interrupt
    identical: bool


def clean_run(backend: str, folder: Path) -> tuple[dict, float]:
    """The uninterrupted run's comparable result and its wall time."""
    out = folder / f"clean-{backend}" / "run.json"
    t0 = time.perf_counter()
    proc = subprocess.run(_command(backend, out), capture_output=True, text=True, env=_env(), timeout=600)
    assert proc.returncode == 0, proc.stderr
    return comparable(out), time.perf_counter() - t0


def interrupt_trial(backend: str, folder: Path, delay: float, clean: dict) -> Trial:
    """SIGINT after ``delay`` s, check what is left, resume, compare with ``clean``."""
    out = folder / "run.json"
    ckpt = folder / "run.checkpoint.jsonl"
    proc = subprocess.Popen(_command(backend, out), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=_env())
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    rc = proc.returncode
    recorded = len(checkpoint_records(ckpt))
    if rc == 130:
        assert stderr.strip().splitlines()[-1:] == ["interrupted"], stderr
        assert "Traceback" not in stderr, stderr
        if out.exists():  # interrupted after run.json (written atomically) while writing the CSVs
            assert comparable(out) == clean
        for rec in checkpoint_records(ckpt):
            # an interrupted solve is never recorded: every recorded flight finished its solve
            assert rec["solver"]["termination"] in ("optimal", "completed"), rec["solver"]
    else:  # the run finished before the signal arrived
        assert rc == 0, (rc, stderr)
    resumed = subprocess.run(_command(backend, out), capture_output=True, text=True, env=_env(), timeout=600)
    assert resumed.returncode == 0, resumed.stderr
    if rc == 130 and recorded:
        assert f"resumed: {recorded} flights replayed" in resumed.stdout, resumed.stdout
    identical = comparable(out) == clean
    return Trial(backend, delay, rc, stderr, recorded, identical)


def startup_time() -> float:
    """Seconds before ``taopdp`` can handle Ctrl-C: interpreter start and ``import taopdp`` (numpy, ...).

    A SIGINT in that window ends Python with a traceback (nothing of the run has started); it is
    outside what these tests check (see the issue note). Measured, with a margin: the machine is shared.
    """
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import taopdp"], check=True, env=_env(), timeout=120)
    return max(STARTUP, 1.5 * (time.perf_counter() - t0) + 0.2)


def run_trials(backend: str, n: int, folder: Path, seed: int = 9) -> list[Trial]:
    """``n`` trials with delays drawn (seeded) between start-up and the clean run's duration."""
    clean, wall = clean_run(backend, folder)
    low = startup_time()
    rng = random.Random(f"{seed}-{backend}")
    trials = []
    for i in range(n):
        d = folder / f"{backend}-{i}"
        d.mkdir()
        trials.append(interrupt_trial(backend, d, rng.uniform(low, max(wall, low + 0.5)), clean))
    return trials


# --- in process, deterministic: the solve of flight k is interrupted or fails ------------------------


class _Flaky(EnumBackend):
    """``enum`` whose solve number ``at`` raises ``KeyboardInterrupt`` or reports ``ERROR``."""

    def __init__(self, at: int, how: str) -> None:
        super().__init__()
        self.at, self.how, self.calls = at, how, 0

    def solve(self, instance, formulation, options=None):
        k, self.calls = self.calls, self.calls + 1
        if k == self.at and self.how == "interrupt":
            raise KeyboardInterrupt
        res = super().solve(instance, formulation, options)
        if k == self.at and self.how == "error":  # a stop that is not a result (e.g. interrupted)
            res = dataclasses.replace(res, termination=TerminationCondition.ERROR, message="stopped")
        return res


@pytest.fixture(scope="module")
def clean_4(sioux_gv, sioux_gt):
    return run_policy(sioux_gv, sioux_gt, "ours", flights=4, backend="enum").comparable()


@pytest.mark.parametrize("at", [0, 2, 3])
@pytest.mark.parametrize("how", ["interrupt", "error"])
def test_interrupted_or_failed_solve_is_not_recorded(sioux_gv, sioux_gt, clean_4, tmp_path, at, how):
    ckpt = tmp_path / "run.checkpoint.jsonl"
    with pytest.raises(KeyboardInterrupt if how == "interrupt" else FlightError):
        run_policy(sioux_gv, sioux_gt, "ours", flights=4, backend=_Flaky(at, how), checkpoint=ckpt)
    assert len(checkpoint_records(ckpt)) == at  # the flights before it, each line complete
    resumed = run_policy(sioux_gv, sioux_gt, "ours", flights=4, backend="enum", checkpoint=ckpt)
    assert resumed.replayed == at
    assert resumed.comparable() == clean_4


def test_failed_flight_exits_1(tmp_path):
    """A flight without a plan (here: a time limit too short for any plan) fails ``run`` with exit 1."""
    out = tmp_path / "run.json"
    cmd = [*TAOPDP, "run", str(INSTANCE), "--dataset", str(DATASET), "--flights", "2", "-b", "enum",
           "--time-limit", "0.000001", "-o", str(out), "--no-plots", "--quiet"]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=_env(), timeout=300)
    assert proc.returncode == 1, proc.stderr
    assert proc.stderr.strip().splitlines()[-1].startswith("error: flight 0"), proc.stderr
    assert "Traceback" not in proc.stderr and not out.exists()


# --- taopdp run in a subprocess, SIGINT at random points ------------------------------------------


@pytest.mark.parametrize("backend, n", [("enum", 3), ("cpsat", 1), ("greedy", 1)])
def test_interrupt_resume(backend, n, tmp_path):
    trials = run_trials(backend, n, tmp_path)
    assert all(t.identical for t in trials), [(t.delay, t.returncode, t.recorded) for t in trials]


@pytest.mark.slow
@pytest.mark.parametrize("backend, n", [("enum", 12), ("cpsat", 6), ("greedy", 6), ("highs", 4)])
def test_interrupt_resume_many(backend, n, tmp_path):
    trials = run_trials(backend, n, tmp_path, seed=2026)
    assert all(t.identical for t in trials), [(t.delay, t.returncode, t.recorded) for t in trials]
    assert any(t.returncode == 130 for t in trials), "no trial was interrupted: delays too long"


if __name__ == "__main__":  # the figures of the issue note
    import tempfile

    n = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    names = sys.argv[2].split(",") if len(sys.argv) > 2 else list(CASES)
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            ts = run_trials(name, n, Path(tmp), seed=2026)
        inter = [t for t in ts if t.returncode == 130]
        print(f"{name}: {len(ts)} trials, {len(inter)} interrupted (exit 130; flights recorded "
              f"{[t.recorded for t in inter]}), {sum(t.identical for t in ts)} identical to the clean run",
              flush=True)
