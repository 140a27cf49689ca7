"""Ground-vehicle (GV) lines for an instance: bus-like loops that give its UAVs their rendezvous.

Each GV line is a loop over four far-apart stops ``a -> b -> c -> d -> a``; its two UAVs ride it in
opposite directions from opposite stops (``a b c d`` and ``c b a d``, as the pair of
``instances/sioux-gv.json``), so flight ``h`` of a UAV flies from its line's stop ``h`` to stop
``h + 1`` (:meth:`taopdp.instance.Instance.for_flight`). Stops are drawn with a seeded generator
among the vertices of the network: every leg between consecutive stops is between 40 % and 70 %
of the UAV range (budget × speed) by shortest path, both ways, so each flight can reach its
rendezvous with room to monitor (:data:`LEG`); a line is kept only if, for each of the four
flights, the heuristics' start plan (:func:`taopdp.backends.heuristic.start.start_routes`) finds
routes for all UAVs so far that fly no edge pair twice (taop-dp's sharing rule, eq. 5). The UAVs
(speed, budget), weights and c are those of the base instance (its first UAV's speed and budget;
the GV period is the budget, T_h); the instance's UAV endpoints are those of flight 0.

``taopdp import-tntp FOLDER --gv-lines N`` builds such an instance from any TNTP network, and
``benchmarks/fleet_instances.py`` the shipped ``*-fleet10`` ones.
"""

from __future__ import annotations

import random
from dataclasses import replace

import numpy as np
from scipy.sparse.csgraph import dijkstra

from taopdp.errors import InstanceError
from taopdp.graph import _csgraph
from taopdp.instance import UAV, GVSchedule, Instance

#: leg length between consecutive stops, as fractions of the UAV range
LEG = (0.4, 0.7)
#: Networks up to this many vertices keep the whole shortest-length matrix; larger ones compute
#: the rows and columns of the stops drawn (two Dijkstra runs per stop).
MATRIX_VERTICES = 3000


class _Lengths:
    """Shortest lengths (metres) of a network: ``frm(a)[v]`` = d(a, v), ``to(a)[v]`` = d(v, a)."""

    def __init__(self, inst: Instance) -> None:
        ids, self.g = _csgraph(inst.network)
        self.ids = list(ids)
        n = len(self.ids)
        self.full = dijkstra(self.g, directed=True) if n <= MATRIX_VERTICES else None
        self._gt = None if self.full is not None else self.g.T.tocsr()
        self._rows: dict[tuple[int, bool], np.ndarray] = {}

    def __len__(self) -> int:
        return len(self.ids)

    def frm(self, a: int) -> np.ndarray:
        if self.full is not None:
            return self.full[a]
        if (a, False) not in self._rows:
            self._rows[a, False] = dijkstra(self.g, directed=True, indices=a)
        return self._rows[a, False]

    def to(self, a: int) -> np.ndarray:
        if self.full is not None:
            return self.full[:, a]
        if (a, True) not in self._rows:
            self._rows[a, True] = dijkstra(self._gt, directed=True, indices=a)
        return self._rows[a, True]


def _line(dist: _Lengths, lo: float, hi: float, rng: random.Random, tries: int = 2000) -> list[int]:
    """Four stops whose consecutive legs (and the closing leg) lie in ``[lo, hi]`` both ways."""
    n = len(dist)

    def fits(a: int) -> np.ndarray:
        f, t = dist.frm(a), dist.to(a)
        return (lo <= f) & (f <= hi) & (lo <= t) & (t <= hi)

    for _ in range(tries):
        a = rng.randrange(n)
        stops = [a]
        for _ in range(3):
            ok = fits(stops[-1])
            cands = [v for v in np.flatnonzero(ok).tolist() if v not in stops]
            if not cands:
                break
            stops.append(rng.choice(cands))
        if len(stops) == 4 and fits(stops[-1])[a]:
            return stops
    raise InstanceError("", "gv_lines", f"no loop of four stops {LEG[0]:.0%}-{LEG[1]:.0%} of the UAV range "
                                        f"({lo:.0f}-{hi:.0f} m) apart by shortest path in {tries} draws; on a "
                                        f"smaller network give a smaller budget (the range is speed x budget)")


def with_gv_lines(base: Instance, n_lines: int, seed: int = 0, *, name: str | None = None,
                  source: str = "taopdp.importers.gv_lines") -> Instance:
    """``base`` with ``2 · n_lines`` UAVs on ``n_lines`` GV lines (module docstring); ``name``
    defaults to ``NAME-fleet{2 · n_lines}``; ``source`` is named in the description.

    Raises
    ------
    InstanceError
        ``n_lines < 1``, or no line is found (four stops the legs allow, a start plan per flight).
    """
    from taopdp.backends.heuristic.start import start_routes
    from taopdp.backends.heuristic.state import Problem
    from taopdp.backends.problem import ProblemData
    from taopdp.formulations import get_formulation

    if isinstance(n_lines, bool) or not isinstance(n_lines, int) or n_lines < 1:
        raise InstanceError("", "gv_lines", f"must be an integer >= 1, got {n_lines!r}")
    u0 = base.uavs[0]
    reach = u0.budget * u0.speed
    dist = _Lengths(base)
    ids = dist.ids
    rng = random.Random(seed)
    uavs: list[UAV] = []
    schedules: list[GVSchedule] = []
    lines = []
    declaration = get_formulation("taop-dp").declare()
    for i in range(n_lines):
        for _ in range(200):
            a, b, c, d = (ids[s] for s in _line(dist, LEG[0] * reach, LEG[1] * reach, rng))
            new_u, new_s = [], []
            for j, cycle in enumerate(((a, b, c, d), (c, b, a, d))):
                uid = f"uav{2 * i + j + 1}"
                new_u.append(UAV(uid, cycle[0], cycle[1], u0.speed, u0.budget))
                new_s.append(GVSchedule(uid, cycle, period=u0.budget))
            trial = replace(base, uavs=tuple(uavs + new_u), gv_schedules=tuple(schedules + new_s))
            if all(start_routes(Problem(ProblemData.build(trial.for_flight(h), declaration))) is not None
                   for h in range(4)):
                break
        else:
            raise InstanceError("", "gv_lines", f"no GV line {i + 1} that leaves a start plan for every flight "
                                                f"in 200 draws; ask for fewer lines")
        uavs += new_u
        schedules += new_s
        lines.append(f"{a}-{b}-{c}-{d}")
    desc = (f"{base.name} with {2 * n_lines} UAVs on {n_lines} GV loop lines {', '.join(lines)} "
            f"(two UAVs per line, opposite directions; legs {LEG[0]:.0%}-{LEG[1]:.0%} of the "
            f"{reach:.0f} m range by shortest path; {source}, seed {seed}); "
            f"UAVs at {u0.speed * 60:.0f} m/min, budget {u0.budget:.0f} s, c = {base.decay:.0f} s")
    return replace(base, name=name or f"{base.name}-fleet{2 * n_lines}", description=desc, uavs=tuple(uavs),
                   gv_schedules=tuple(schedules))
