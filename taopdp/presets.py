"""The paper's Sioux Falls instances (:mod:`taopdp.paper` parameters), built from the TNTP files
shipped in ``taopdp/data/tntp/SiouxFalls``."""

from __future__ import annotations

import os
from pathlib import Path

from taopdp.importers.tntp_network import network_from_tntp
from taopdp.instance import UAV, GVSchedule, Instance
from taopdp.paper import PAPER_BUDGET, PAPER_DECAY, PAPER_SPEED
from taopdp.resources import data_path

#: Sioux Falls GV rendezvous cycles (paper, "Experimental Design"), one rendezvous every 30 min.
SIOUX_GV_CYCLES = {"uav1": (4, 22, 6, 24), "uav2": (22, 4, 24, 6)}


def sioux_falls(data_dir: str | os.PathLike[str] | None = None) -> Instance:
    """``instances/sioux.json``: the paper's single-flight Sioux Falls instance.

    24 nodes, 76 directed edges with great-circle lengths (R = 6,371,000 m); 2 UAVs at 1000 m/min
    with a 1800 s budget, UAV 1 from 4 to 22 and UAV 2 from 22 to 4; all weights 1; c = 900 s.

    Parameters
    ----------
    data_dir
        Folder with ``SiouxFalls_net.tntp`` and ``SiouxFalls_node.tntp``; default: the copy
        shipped in the package.
    """
    d = Path(data_dir) if data_dir else data_path("tntp", "SiouxFalls")
    net = network_from_tntp(d / "SiouxFalls_net.tntp", d / "SiouxFalls_node.tntp")
    uavs = (UAV("uav1", 4, 22, PAPER_SPEED, PAPER_BUDGET), UAV("uav2", 22, 4, PAPER_SPEED, PAPER_BUDGET))
    return Instance("sioux", net, uavs, (1.0,) * net.n_edges, PAPER_DECAY,
                    description="Sioux Falls (TNTP), paper setting: 2 UAVs, 30-min flight, c = 15 min")


def sioux_falls_gv(data_dir: str | os.PathLike[str] | None = None) -> Instance:
    """``instances/sioux-gv.json``: Sioux Falls with the paper's GV rendezvous schedules
    (:data:`SIOUX_GV_CYCLES`), set up for flight 0; ``data_dir`` as in :func:`sioux_falls`."""
    base = sioux_falls(data_dir)
    gv = tuple(GVSchedule(u, cyc, PAPER_BUDGET, 0.0) for u, cyc in SIOUX_GV_CYCLES.items())
    inst = Instance("sioux-gv", base.network, base.uavs, base.weights, base.decay, gv_schedules=gv,
                    description="Sioux Falls with GV rendezvous cycles 4-22-6-24 (UAV 1), 22-4-24-6 (UAV 2)")
    return inst.for_flight(0)
