"""SUMO ground truth: network build, demand, libsumo recording runs, and the GroundTruth dataset.

Only the dataset API is imported here (cheap, no SUMO needed); the simulation modules are
:mod:`~taopdp.simulation.network`, :mod:`~taopdp.simulation.demand`,
:mod:`~taopdp.simulation.assignment`, :mod:`~taopdp.simulation.runner` and the CLI
:mod:`~taopdp.simulation.cli`. See ``docs/simulation.md``.
"""

from taopdp.simulation.dataset import (
    DatasetError,
    GroundTruth,
    load_ground_truth,
    network_hash,
    save_ground_truth,
)

__all__ = ["DatasetError", "GroundTruth", "load_ground_truth", "network_hash", "save_ground_truth"]
