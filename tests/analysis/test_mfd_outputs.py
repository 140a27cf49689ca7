"""``mfd.json`` is strict JSON (issue 9): a missing error is ``null`` and ``null_reasons`` says
why; every shipped JSON result parses with a strict reader."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
from cli_helpers import strict_loads

from taopdp.analysis.mfd import MFDSeries
from taopdp.analysis.mfd_report import errors_csv, mfd_json

ROOT = Path(__file__).resolve().parents[2]


def _study():
    row = {c: 1.5 for c in ("rmse_flow", "rmse_density", "rmse_speed", "nrmse_flow", "nrmse_density",
                            "nrmse_speed", "fit_rmse_flow_density", "fit_rmse_speed_density",
                            "q_max_truth", "q_max_estimate", "k_c_truth", "k_c_estimate")}
    row.update(label="ours", intervals=np.int64(12), fit_rmse_flow_speed=float("nan"), rmse_speed=np.float64(2.0))
    # a truth with a loop in each peak window and a defined night speed: the loops add no null
    clock = np.array([1.0, 6.0, 7.0, 8.0, 14.0, 15.0, 16.0])
    k, q, v = (np.array(a, dtype=float) for a in ([0, 0, 1, 1, 0, 1, 1], [0, 0, 1, 0, 0, 1, 0],
                                                    [11, 10, 8, 9, 10, 7, 9]))
    truth = MFDSeries("truth", np.arange(7) * 600.0, clock, q, k, v)
    return SimpleNamespace(config={"flights": 1, "start": 0.0}, errors=[row], truth=truth,
                           estimates={"ours": truth}, window=np.ones(7, dtype=bool))


def test_mfd_json_null_with_reason():
    doc = strict_loads(mfd_json(_study()))
    e = doc["errors"][0]
    assert e["fit_rmse_flow_speed"] is None and e["rmse_speed"] == 2.0 and e["intervals"] == 12
    assert doc["null_reasons"] == {"fit_rmse_flow_speed": "the two series share no x range"}
    assert "nan" not in errors_csv(_study()).lower()


def test_shipped_json_results_are_strict():
    files = sorted((ROOT / "results").rglob("*.json"))
    assert files
    for f in files:
        strict_loads(f.read_text())
