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
    """SIGINT as soon as the process runs: whatever it is loading, one line and exit 130."""
    code = "from taopdp.entry import main; import sys; sys.argv = ['taopdp', 'backends']; main()"
    for delay in (0.05, 0.15, 0.3):
        proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
        if proc.returncode == 0:                   # it had already finished: nothing to interrupt
            continue
        assert proc.returncode == 130, (delay, proc.returncode, err)
        assert err.strip().splitlines() == ["interrupted"], (delay, err)
