"""Fault injection (issue 9): hypothesis-generated bad datasets, bad TNTP files and bad numeric
options for solve / verify / run / calibrate / import-tntp.

Every case must end with exit code 2 and one line ``error: ...`` on standard error (no traceback),
and leave no output file behind. The normal suite tries a few dozen cases per test; the
``slow`` variants try many more.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import run_main
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from taopdp.instance import load_instance
from taopdp.simulation.dataset import DatasetError, load_ground_truth, network_hash

ROOT = Path(__file__).resolve().parent.parent
SIOUX_GV = load_instance(ROOT / "instances" / "sioux-gv.json")
EDGE_IDS = [e.id for e in SIOUX_GV.network.edges]
E, T = len(EDGE_IDS), 8
SIOUX_TNTP = ROOT / "taopdp" / "data" / "tntp" / "SiouxFalls"
FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SLOW = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    """The console entry point in-process (:func:`cli_helpers.run_main`; hypothesis examples cannot
    share pytest's ``capsys``, so the output is redirected here): exit code, stdout, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = run_main(argv)
    return code, out.getvalue(), err.getvalue()


def assert_one_line_error(code: int, err: str, *needles: str) -> None:
    assert code == 2, err
    assert "Traceback" not in err and err.count("\n") == 1 and err.startswith("error: "), err
    for n in needles:
        assert n in err, (n, err)


# ---- bad datasets ------------------------------------------------------------------------------

def good_arrays(seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    flow = rng.integers(0, 40, size=(E, T)).astype(float)
    meta = {"format": "taopdp-groundtruth", "version": 1, "network_hash": network_hash(SIOUX_GV.network)}
    return {"edge_ids": np.array(EDGE_IDS), "flow": flow, "density": rng.uniform(0, 20, (E, T)),
            "speed": rng.uniform(2, 14, (E, T)), "interval": np.array(600.0), "start": np.array(0.0),
            "metadata": np.array(json.dumps(meta)), "extra_entered": flow.copy()}


def npz_bytes(arrs: dict[str, np.ndarray]) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrs)
    return buf.getvalue()


VALUE_ARRAYS = ["flow", "density", "speed", "extra_entered"]
BAD_VALUES = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "negative": -1.0}


@st.composite
def bad_dataset(draw) -> tuple[str, bytes]:
    """``(kind, file content)`` of a ground-truth file that must be refused."""
    kind = draw(st.sampled_from(["value", "shape", "dtype", "missing", "truncated", "not-npz", "npy",
                                 "scalar"]))
    arrs = good_arrays(draw(st.integers(0, 3)))
    if kind == "value":
        name = draw(st.sampled_from(VALUE_ARRAYS))
        what = draw(st.sampled_from([k for k in BAD_VALUES if not (name == "speed" and k == "nan")]))
        i, k = draw(st.integers(0, E - 1)), draw(st.integers(0, T - 1))
        bad = BAD_VALUES[what] if what != "negative" else -draw(st.floats(1e-9, 1e6))
        arrs[name][i, k] = bad
        return f"value:{what}", npz_bytes(arrs)
    if kind == "shape":
        name = draw(st.sampled_from(VALUE_ARRAYS))
        de, dt = draw(st.sampled_from([(-1, 0), (1, 0), (0, -1), (0, 1), (-E, 0)]))
        shape = draw(st.sampled_from([(E + de, T + dt), (E * T,), (E, T, 1)]))
        if shape == (E, T):
            shape = (E, T + 1)
        arrs[name] = np.ones(shape)
        return "shape", npz_bytes(arrs)
    if kind == "dtype":
        name = draw(st.sampled_from(VALUE_ARRAYS + ["edge_ids"]))
        bad = draw(st.sampled_from(["str", "bool", "complex", "int-ids"]))
        if name == "edge_ids":
            arrs[name] = np.arange(E)
        else:
            arrs[name] = {"str": np.full((E, T), "1.5"), "bool": np.ones((E, T), dtype=bool),
                          "complex": np.ones((E, T), dtype=complex), "int-ids": np.full((E, T), "x")}[bad]
        return "dtype", npz_bytes(arrs)
    if kind == "missing":
        names = ["edge_ids", "flow", "density", "speed", "interval", "start", "metadata"]
        drop = draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
        for n in drop:
            del arrs[n]
        return "missing", npz_bytes(arrs)
    if kind == "truncated":
        good = npz_bytes(arrs)
        return "truncated", good[: draw(st.integers(0, len(good) - 1))]
    if kind == "not-npz":
        return "not-npz", draw(st.binary(max_size=200)).replace(b"PK", b"pk")
    if kind == "npy":
        buf = io.BytesIO()
        np.save(buf, arrs["flow"])
        return "npy", buf.getvalue()
    name = draw(st.sampled_from(["interval", "start"]))
    arrs[name] = np.array(draw(st.sampled_from([math.nan, math.inf, -600.0] + ([0.0] if name == "interval" else []))))
    return "scalar", npz_bytes(arrs)


def _check_bad_dataset(case) -> None:
    kind, content = case
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "gt.npz"
        p.write_bytes(content)
        with pytest.raises(DatasetError) as err:
            load_ground_truth(p, SIOUX_GV)
        msg = str(err.value)
        assert msg.startswith(str(p)) and "\n" not in msg, (kind, msg)
        if kind.startswith("value:"):
            assert "[edge '" in msg and "interval " in msg, msg


@FAST
@given(bad_dataset())
def test_bad_datasets_are_refused(case):
    _check_bad_dataset(case)


@pytest.mark.slow
@SLOW
@given(bad_dataset())
def test_bad_datasets_are_refused_many(case):
    _check_bad_dataset(case)


def test_good_dataset_loads():
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "gt.npz"
        p.write_bytes(npz_bytes(good_arrays()))
        assert load_ground_truth(p, SIOUX_GV).n_intervals == T


# ---- bad datasets and arguments through the CLI ---------------------------------------------------

@FAST
@given(bad_dataset(), st.sampled_from(["run", "calibrate"]))
def test_run_and_calibrate_refuse_bad_datasets(case, command):
    kind, content = case
    with tempfile.TemporaryDirectory() as tmp:
        data, out = Path(tmp) / "gt.npz", Path(tmp) / "out" / "result.json"
        data.write_bytes(content)
        argv = (["run", "sioux-gv", "--dataset", str(data), "--flights", "1", "--no-plots", "-o", str(out)]
                if command == "run" else ["calibrate", str(data), "--instance", "sioux-gv", "-o", str(out)])
        code, _, err = run_cli(argv)
        assert_one_line_error(code, err, "gt.npz")
        assert not out.exists() and not list(out.parent.glob("*")) if out.parent.exists() else True


#: (command line before the option, option, allowed range as (lo, lo_open, hi, hi_open), integer)
NUMERIC = [
    (["solve", "sioux"], "--beta", (0, True, 1, False), False),
    (["solve", "sioux"], "--time-limit", (0, True, None, False), False),
    (["solve", "sioux"], "--gap", (0, False, None, False), False),
    (["solve", "sioux"], "--threads", (1, False, None, False), True),
    (["solve", "sioux"], "--seed", (0, False, None, False), True),
    (["verify", "sioux", "no-result.json"], "--beta", (0, True, 1, False), False),
    (["run", "sioux-gv", "--dataset", "synthetic"], "--flights", (1, False, None, False), True),
    (["run", "sioux-gv", "--dataset", "synthetic"], "--time-limit", (0, True, None, False), False),
    (["run", "sioux-gv", "--dataset", "synthetic"], "--decay", (0, True, None, False), False),
    (["run", "sioux-gv", "--dataset", "synthetic"], "--threads", (1, False, None, False), True),
    (["calibrate", "synthetic", "--instance", "sioux-gv"], "--horizon", (0, True, None, False), False),
    (["calibrate", "synthetic", "--instance", "sioux-gv"], "--reps", (1, False, None, False), True),
    (["import-tntp", str(SIOUX_TNTP)], "--reach", (0, True, 1, False), False),
    (["import-tntp", str(SIOUX_TNTP)], "--speed", (0, True, None, False), False),
    (["import-tntp", str(SIOUX_TNTP)], "--budget", (0, True, None, False), False),
    (["import-tntp", str(SIOUX_TNTP)], "--decay", (0, True, None, False), False),
    (["import-tntp", str(SIOUX_TNTP)], "--weight", (0, False, None, False), False),
    (["import-tntp", str(SIOUX_TNTP)], "--n-uavs", (1, False, None, False), True),
]


@st.composite
def bad_option(draw):
    """``(argv, option, value)`` with ``value`` outside the option's range."""
    head, opt, (lo, lo_open, hi, hi_open), integer = draw(st.sampled_from(NUMERIC))
    if integer:
        value = str(draw(st.integers(-10**6, lo - 1)))
    else:
        below = (st.floats(max_value=lo, allow_nan=False, allow_infinity=False, exclude_max=not lo_open)
                 .filter(lambda v: not (v == lo and not lo_open)))
        choices = [below, st.sampled_from([math.nan, math.inf, -math.inf])]
        if hi is not None:
            choices.append(st.floats(min_value=hi, allow_nan=False, allow_infinity=False, exclude_min=not hi_open)
                           .filter(lambda v: v != hi or hi_open))
        value = repr(float(draw(st.one_of(choices))))
    return head, opt, value


def _check_bad_option(case) -> None:
    head, opt, value = case
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out.json"
        argv = [*head, opt, value]
        if head[0] in ("solve", "run", "calibrate", "import-tntp"):
            argv += ["-o", str(out)]
        code, stdout, err = run_cli(argv)
        assert_one_line_error(code, err, f"error: {opt} must be ", ", got ")
        assert not out.exists() and not list(Path(tmp).iterdir())


@FAST
@given(bad_option())
def test_numeric_options_out_of_range(case):
    _check_bad_option(case)


@pytest.mark.slow
@SLOW
@given(bad_option())
def test_numeric_options_out_of_range_many(case):
    _check_bad_option(case)


@pytest.mark.parametrize("argv, message", [
    (["run", "sioux-gv", "--dataset", "synthetic", "--flights", "0"], "--flights must be >= 1 (GV legs), got 0"),
    (["run", "sioux-gv", "--dataset", "synthetic", "--coverage", "150"], "--coverage must be in [0, 100] %, got '150'"),
    (["run", "sioux-gv", "--dataset", "synthetic", "--time-limit", "-1"], "--time-limit must be > 0 s, got -1.0"),
    (["solve", "sioux", "--beta", "5"], "--beta must be in (0, 1] (OTOP-RV exponent, eq. 16), got 5.0"),
    (["solve", "sioux", "--time-limit", "inf"], "--time-limit must be finite and > 0 s, got inf"),
    (["import-tntp", str(SIOUX_TNTP), "-o", "x.json", "--reach", "2"],
     "--reach must be in (0, 1] (fraction of speed × budget), got 2.0"),
    (["import-tntp", str(SIOUX_TNTP), "-o", "x.json", "--speed", "0"], "--speed must be > 0 m/s, got 0.0"),
    (["import-tntp", str(SIOUX_TNTP), "-o", "x.json", "--budget", "-1"], "--budget must be > 0 s, got -1.0"),
    (["calibrate", "synthetic", "--instance", "sioux-gv", "--horizon", "-5"], "--horizon must be > 0 s"),
    (["experiment", "--workers", "0"], "--workers must be >= 1 workers, got 0"),
    (["mfd", "--flights", "0"], "--flights must be >= 1 (GV legs)"),
    (["experiment", "--coverages", "0,150"], "--coverages must be in [0, 100] %, got '150'"),
    (["simulate", "run", "sioux", "--hours", "0", "-o", "x.npz"], "--hours must be > 0 h, got 0.0"),
    (["simulate", "build-network", "sioux", "--speed", "0"], "--speed must be > 0 m/s"),
])
def test_reported_options(argv, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_cli(argv)
    assert_one_line_error(code, err, message)
    assert not list(tmp_path.iterdir())


# ---- bad TNTP folders through import-tntp ---------------------------------------------------------

@st.composite
def bad_tntp(draw):
    """``(kind, file name, new content)`` for one file of the Sioux Falls TNTP folder."""
    net = (SIOUX_TNTP / "SiouxFalls_net.tntp").read_text()
    node = (SIOUX_TNTP / "SiouxFalls_node.tntp").read_text()
    kind = draw(st.sampled_from(["net-truncated", "node-truncated", "net-value", "header"]))
    if kind == "net-truncated":
        start = net.index("<END OF METADATA>")
        cut = draw(st.integers(start, len(net) - 3))
        return kind, "SiouxFalls_net.tntp", net[:cut]
    if kind == "node-truncated":
        cut = draw(st.integers(len("Node\tX\tY\t;\n") + 1, len(node) - 3))
        return kind, "SiouxFalls_node.tntp", node[:cut]
    if kind == "net-value":
        bad = draw(st.sampled_from(["nan", "-1", "inf", "x"]))
        return kind, "SiouxFalls_net.tntp", net.replace("25900.20064", bad, 1)
    n = draw(st.sampled_from([0, 1, 75, 77, 1000]))
    return kind, "SiouxFalls_net.tntp", net.replace("<NUMBER OF LINKS> 76", f"<NUMBER OF LINKS> {n}")


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(bad_tntp())
def test_import_tntp_refuses_damaged_files(case):
    kind, name, content = case
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "net"
        shutil.copytree(SIOUX_TNTP, folder)
        (folder / name).write_text(content)
        out = Path(tmp) / "x.json"
        code, _, err = run_cli(["import-tntp", str(folder), "-o", str(out)])
        # a node file cut inside the last coordinate can still be complete: then it imports
        if code == 0 and kind == "node-truncated":
            return
        assert_one_line_error(code, err, "SiouxFalls_")
        assert not out.exists()


def _numeric_options():
    """``(command path, option)`` of every int/float option of the ``taopdp`` command tree."""
    import typer

    from taopdp.cli import app

    found = []

    def walk(cmd, path):
        for name, sub in getattr(cmd, "commands", {}).items():
            walk(sub, f"{path} {name}".strip())
        for p in getattr(cmd, "params", []):
            td = getattr(p, "type_descriptor", None)
            ann = getattr(td, "annotation", None) if td is not None else None
            kind = getattr(getattr(p, "type", None), "name", None)
            if ann in (int, float) or kind in ("integer", "float"):
                found.append((path, p.opts[0], p.callback is not None))

    walk(typer.main.get_command(app), "")
    return found


def test_every_numeric_option_is_range_checked():
    """A new int/float option without a range check (taopdp.cli_options) fails here."""
    found = _numeric_options()
    assert len(found) >= 40 and {"solve", "run", "import-tntp", "calibrate"} <= {p for p, _, _ in found}
    assert [(p, o) for p, o, ok in found if not ok] == []
