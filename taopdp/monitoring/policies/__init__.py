"""Weight-update policies of the multi-flight driver (Algorithm 2, "Baseline Models").

A policy says which formulation each flight solves and how the weights are set: Step 0
(:meth:`Policy.initial_weights`, ``w = D_0`` for every shipped policy) and Step 2
(:meth:`Policy.next_weights`, e.g. ``w = D · f(v)``). The driver owns everything else
(observation, estimation, demand levels, revisit intervals, fixed sensors).

Adding a policy: one module here with a :class:`Policy` subclass, and one line in
:data:`POLICIES` (see docs/multi-flight.md).
"""

from __future__ import annotations

import importlib

from taopdp.monitoring.errors import PolicyError
from taopdp.monitoring.policies.base import Policy, WeightInputs

#: name -> "module:Class".
POLICIES: dict[str, str] = {
    "ours": "taopdp.monitoring.policies.ours:Ours",
    "linear": "taopdp.monitoring.policies.linear:LinearInfo",
    "noinfo": "taopdp.monitoring.policies.noinfo:NoInfo",
    "otop-rv": "taopdp.monitoring.policies.otop_rv:OtopRVBaseline",
    "linear-d2": "taopdp.monitoring.policies.linear_d2:LinearInfoD2",
    "expected-error": "taopdp.monitoring.policies.expected_error:ExpectedError",
    "info-gain": "taopdp.monitoring.policies.info_gain:InfoGain",
}


def get_policy(name: str | Policy, **params) -> Policy:
    """Policy by name (``ours``, ``linear``, ``noinfo``, ``otop-rv``); parameters pass through."""
    if isinstance(name, Policy):
        return name
    try:
        target = POLICIES[name]
    except (KeyError, TypeError):
        raise PolicyError(f"unknown policy {name!r}; choose one of {', '.join(POLICIES)}") from None
    module, cls = target.split(":")
    try:
        return getattr(importlib.import_module(module), cls)(**params)
    except TypeError as exc:
        raise PolicyError(f"policy {name!r}: bad parameters {sorted(params)} ({exc})") from None


__all__ = ["POLICIES", "Policy", "WeightInputs", "get_policy"]
