"""Ctrl-C while ``bnp`` runs its compiled labelling: one line ``interrupted`` and exit 130.

The signal lands in the loop's object-mode clock, the only Python code that runs inside it, where
numba turns the KeyboardInterrupt into a SystemError (a traceback and exit 1 before
:func:`taopdp.backends.bnp.pricing._compiled` turned it back). Berlin-Friedrichshain with 2 UAVs
spends its 60 s limit almost wholly in that loop.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

TAOPDP = Path(sys.executable).with_name("taopdp")


@pytest.mark.parametrize("delay", [4.0, 8.0])
def test_ctrl_c_inside_the_compiled_labelling(delay):
    proc = subprocess.Popen([str(TAOPDP), "solve", "berlin-friedrichshain", "-b", "bnp", "--time-limit", "60"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err[-2000:]
    assert err.strip().splitlines() == ["interrupted"]
