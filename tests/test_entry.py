"""The console script: the public API loads lazily, and Ctrl-C while loading is an interrupt."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import taopdp


def test_public_api_names_resolve():
    for name in taopdp.__all__:
        assert getattr(taopdp, name) is not None, name
    assert sorted(taopdp.__all__) == sorted(["__version__", *taopdp._API])


def test_import_taopdp_loads_no_backend():
    code = "import sys, taopdp; print(any(m.startswith('taopdp.backends') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_ctrl_c_while_loading_is_one_line_and_130():
    """SIGINT while the CLI loads (or later): one line and exit 130.

    The child says ``ready`` once :mod:`taopdp.entry` is imported: before that the interpreter
    itself is starting up (site packages, the editable-install finder), where no taopdp code runs
    yet and a Ctrl-C is Python's own.
    """
    code = ("import sys, taopdp.entry; sys.stderr.write('ready\\n'); sys.stderr.flush(); "
            "sys.argv = ['taopdp', 'backends']; taopdp.entry.main()")
    interrupted = 0
    # not 0: a signal sent the instant ``ready`` arrives can land in the few bytecodes of this
    # harness between the write and ``main()`` (a traceback in ``<string>``, seen on an idle machine)
    for delay in (0.005, 0.02, 0.05, 0.1, 0.2):
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
        assert proc.stderr is not None and proc.stderr.readline() == "ready\n"
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
        if proc.returncode == 0:                   # it had already finished: nothing to interrupt
            continue
        interrupted += 1
        assert proc.returncode == 130, (delay, proc.returncode, err)
        assert err.strip().splitlines() == ["interrupted"], (delay, err)
    assert interrupted, "no trial was interrupted: the CLI loads faster than the first delay"


def test_solve_is_the_function_even_after_the_cli_loaded():
    """``taopdp.solve`` stays the function once the CLI's own modules are imported."""
    import taopdp.cli  # noqa: F401  (imports taopdp.solving)

    assert callable(taopdp.solve) and taopdp.solve.__module__ == "taopdp.solving"


def test_calling_main_in_process_leaves_sigint_alone(monkeypatch):
    """A test or notebook calling ``taopdp.cli.main`` is not the program: SIGINT stays as it was."""
    from taopdp.cli import main

    before = signal.getsignal(signal.SIGINT)
    monkeypatch.setattr(sys, "argv", ["taopdp", "solvee"])
    try:
        main()
    except SystemExit as exc:
        assert exc.code == 2
    assert signal.getsignal(signal.SIGINT) is before
