"""The pieces of Algorithm 2: the validated run setup, the monitoring state and the pure flight step."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from taopdp.backends import get_backend
from taopdp.monitoring.errors import DatasetError, RunError, ScenarioError
from taopdp.monitoring.flight import fly
from taopdp.monitoring.policies import get_policy
from taopdp.monitoring.rerouting import RendezvousChange
from taopdp.monitoring.setup import RunSetup
from taopdp.monitoring.state import MonitoringState
from taopdp.monitoring.tasks import flight_instance, leg_tasks
from taopdp.plan import Plan, Route


def _setup(inst, gt, **kw):
    return RunSetup(inst, gt, get_policy("ours"), get_backend("enum"), **kw)


def test_setup_is_frozen_and_validated(sioux_gv, sioux_gt):
    s = _setup(sioux_gv, sioux_gt, flights=2, coverage=0.5, seed=3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.flights = 3
    assert s.period == 1800.0 and s.horizon == 3600.0 and s.truth.shape == (76, 6)
    assert s.covered.sum() == 38 and s.options.seed == 3
    assert "dataset" in s.config and "dataset" not in s.fingerprint
    with pytest.raises(RunError, match="flights must be a positive integer"):
        _setup(sioux_gv, sioux_gt, flights=0)
    with pytest.raises(DatasetError, match="lower --flights"):
        _setup(sioux_gv, sioux_gt, flights=200)
    with pytest.raises(ScenarioError, match="strictly inside"):
        _setup(sioux_gv, sioux_gt, flights=1, events=(RendezvousChange(1800.0, "uav1", 21),))


def test_fly_is_pure_and_state_observes_what_it_returns(sioux_gv, sioux_gt):
    s = _setup(sioux_gv, sioux_gt, flights=1)
    tasks = leg_tasks(s, 0, s.rendezvous(0))
    inst = flight_instance(s, tasks, np.ones(76), 0)
    # hand-made routes from the GV rendezvous (4 and 22) to the next ones (22 and 4)
    plan = Plan((Route("uav1", (4, 5, 9, 10, 15, 22)), Route("uav2", (22, 21, 24, 13, 12, 11, 4))))
    a, b = fly(inst, tasks, plan), fly(inst, tasks, plan)
    assert a == b and a.flown == {"uav1": [4, 5, 9, 10, 15, 22], "uav2": [22, 21, 24, 13, 12, 11, 4]}
    assert len(a.observations) == 2 * 11 and not a.restarts
    state = MonitoringState.initial(s)
    before = state.weight_inputs(1800.0, 1)
    assert np.all(before.revisit == 1800.0)
    state.observe(a.observations)
    after = state.weight_inputs(1800.0, 1)
    seen = a.observed_edges()
    assert np.all(after.revisit[seen] < 1800.0) and state.ever.sum() == len(seen) == 22
    assert state.observed.sum() == 22
