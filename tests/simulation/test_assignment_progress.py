"""Progress and interruption of the route assignment (issue 12): duaIterate's iterations are
reported while it runs, and Ctrl-C ends it with every process it started and leaves no route-mix
cache. A fake duaIterate (a Python script printing duaIterate's progress lines) keeps these fast;
the end-to-end Ctrl-C of ``taopdp simulate run`` uses the real one on a tiny window."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from taopdp.simulation.assignment import parse_dua_line, run_dua
from taopdp.simulation.runner import SimulationError
from taopdp.simulation.sumo_env import sumo_environ

ROOT = Path(__file__).resolve().parents[2]

#: duaIterate's output for 2 iterations (as SUMO 1.28 prints it), with the lines between phases.
DUA_OUTPUT = """\
> Executing step 0
>> Running router on trips.xml
>>> Begin time: 2026-12-15 16:00:00
>>> End time: 2026-12-15 16:00:01
>>> Duration: 0:00:01
>> Running simulation
>>> Begin time: 2026-12-15 16:00:01
> Executing step 1
>> Running router on 000/trips_000.rou.alt.xml
>> Running simulation
>> Smoothing edge weights
"""


def test_parse_dua_line():
    events, k = [], 0
    for line in DUA_OUTPUT.splitlines(keepends=True):
        ev = parse_dua_line(line, k)
        if ev is not None:
            k = ev[0]
            events.append(ev)
    assert events == [(0, "routing"), (0, "simulating"), (1, "routing"), (1, "simulating")]
    assert parse_dua_line("> Executing step 12\n", 3) == (12, "routing")
    assert parse_dua_line(">>> Executing step 1", 0) is None


FAKE = """\
import subprocess, sys, time
from pathlib import Path
d = Path(sys.argv[1])
for k in range(3):
    print(f"> Executing step {k}", flush=True)
    if k == 1:   # a 'router' that would run long; its pid tells the test whether it was ended
        child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
        (d / "child.pid").write_text(str(child.pid))
        child.wait()
    print(">> Running simulation", flush=True)
if len(sys.argv) > 2:
    print("Error: something failed", flush=True)
    sys.exit(int(sys.argv[2]))
(d / "finished").write_text("")
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie (ended, not yet reaped by its parent) counts as ended
    stat = Path(f"/proc/{pid}/stat")
    return not (stat.is_file() and stat.read_text().split(")")[-1].split()[0] == "Z")


def test_run_dua_reports_iterations_while_running(tmp_path):
    fake = tmp_path / "fake_dua.py"
    fake.write_text(FAKE.replace("time.sleep(60)", "pass"))
    calls = []
    run_dua([sys.executable, str(fake), str(tmp_path)], cwd=tmp_path, log=tmp_path / "dua.out", iterations=3,
            progress=lambda k, n, phase: calls.append((k, n, phase)))
    assert calls == [(k, 3, p) for k in range(3) for p in ("routing", "simulating")]
    assert (tmp_path / "finished").is_file()
    assert "> Executing step 2" in (tmp_path / "dua.out").read_text()


def test_interrupt_ends_dua_and_its_children(tmp_path):
    fake = tmp_path / "fake_dua.py"
    fake.write_text(FAKE)

    def progress(k, n, phase):
        if k == 1:
            while not (tmp_path / "child.pid").is_file():   # the long 'router' has started
                time.sleep(0.05)
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_dua([sys.executable, str(fake), str(tmp_path)], cwd=tmp_path, log=tmp_path / "dua.out",
                iterations=3, progress=progress)
    assert not (tmp_path / "finished").exists()          # stopped mid-run, not after the fact
    child = int((tmp_path / "child.pid").read_text())
    for _ in range(100):
        if not _alive(child):
            break
        time.sleep(0.05)
    assert not _alive(child), "the process started by duaIterate outlived the interrupt"


def test_failed_dua_is_one_clear_error(tmp_path):
    fake = tmp_path / "fake_dua.py"
    fake.write_text(FAKE.replace("time.sleep(60)", "pass"))
    with pytest.raises(SimulationError, match=r"duaIterate failed \(exit 3\): .*Error: something failed"):
        run_dua([sys.executable, str(fake), str(tmp_path), "3"], cwd=tmp_path, log=tmp_path / "dua.out",
                iterations=3)


@pytest.mark.slow
def test_ctrl_c_during_assignment_then_resume(tmp_path):
    """``taopdp simulate run`` with a real (tiny) duaIterate: SIGINT once the first iteration's folder
    exists gives ``interrupted`` and exit 130, no route-mix cache and no SUMO process left; the same
    command with ``--resume`` then completes."""
    out = tmp_path / "gt.npz"
    work = tmp_path / "gt.work"
    args = [sys.executable, "-m", "taopdp.simulation.cli", "run", str(ROOT / "instances" / "sioux.json"),
            "--hours", "0.166667", "--warmup-hours", "0.166667", "--scale", "0.01", "--dua-iterations", "3",
            "--dua-window-hours", "0.166667", "--quiet", "--output", str(out)]
    proc = subprocess.Popen(args, env=sumo_environ(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=ROOT)
    deadline = time.monotonic() + 120
    while not (work / "dua" / "001").is_dir() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before the assignment's second iteration"
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "interrupted"
    assert "Traceback" not in err
    assert not (work / "route_mix.json").exists() and not out.exists()
    left = subprocess.run(["pgrep", "-f", str(work)], capture_output=True, text=True).stdout.split()
    assert not left, f"SUMO processes left: {left}"
    done = subprocess.run(args + ["--resume"], env=sumo_environ(), capture_output=True, text=True, cwd=ROOT,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    cache = json.loads((work / "route_mix.json").read_text())
    assert cache["info"]["iterations"] == 3 and out.is_file()
