"""Multi-flight monitoring: information-loss curves (Algorithm 1), weight-update policies, the
multi-flight driver (Algorithm 2) with rerouting and sensor-integration hooks, estimation and MAE.

Main entry points (imported lazily, so ``import taopdp.monitoring`` stays cheap)::

    from taopdp.monitoring import run_policy, calibrate, get_policy, get_curve
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "run_policy": "taopdp.monitoring.driver",
    "RunResult": "taopdp.monitoring.records",
    "FlightRecord": "taopdp.monitoring.records",
    "RunSetup": "taopdp.monitoring.setup",
    "MonitoringState": "taopdp.monitoring.state",
    "write_outputs": "taopdp.monitoring.outputs",
    "calibrate": "taopdp.monitoring.calibrate",
    "Calibration": "taopdp.monitoring.calibrate",
    "get_curve": "taopdp.monitoring.curves",
    "load_curve": "taopdp.monitoring.curves",
    "PAPER_EQ14": "taopdp.monitoring.curves",
    "get_policy": "taopdp.monitoring.policies",
    "POLICIES": "taopdp.monitoring.policies",
    "Policy": "taopdp.monitoring.policies",
    "RendezvousChange": "taopdp.monitoring.rerouting",
    "ExternalObservation": "taopdp.monitoring.scenario",
    "load_scenario": "taopdp.monitoring.scenario",
}


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'taopdp.monitoring' has no attribute {name!r}")


__all__ = sorted(_EXPORTS)
