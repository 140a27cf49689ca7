"""Classic node-based Team Orienteering (Chao, Golden & Wasil 1996), for published benchmarks.

Maximise the sum of prizes of the vertices visited (each collected once); every route goes from
its start to its end vertex within the budget; a vertex other than a start/end is visited by at
most one UAV.

Reference MILP: compiled from :meth:`Top.declare` by :mod:`taopdp.backends.pyomo_milp` on the
instance's directed graph (complete for Chao instances). Blocks: ``objective`` (max Σ_v p_v Σ_k
y_vk over vertices that are no UAV's start or end, plus the constant prizes of those depots, which
every plan collects), ``leave_start``, ``enter_end``, ``flow`` (as eqs. 2–4 of P1), ``subtour``
(MTZ, as eq. 7), ``eq8_budget`` (Σ t_ijk x_ijk ≤ T_k), ``visit_def`` (y_vk = Σ_i x_ivk) and
``visit_once`` (Σ_k y_vk ≤ 1). Big-M, arc fixing, closed tours and the strengthened routing cuts
as in :mod:`taopdp.backends.pyomo_milp.routing`; the strengthened variant also adds arrival times
``s_z`` on arcs with the time-flow cuts (``s_z_min``, ``s_z_max``, ``s_time_flow``),
``s_no_2cycle`` (x_ijk + x_jik <= y_ik) and ``s_symmetry`` (identical UAVs ordered by the prize
they collect).
"""

from __future__ import annotations

from taopdp.formulations.base import Formulation
from taopdp.formulations.model import VERTEX_ONCE, Declaration
from taopdp.formulations.terms import VertexPrize


class Top(Formulation):
    """Team Orienteering Problem with prizes on vertices."""

    name = "top"
    summary = "classic node-based team orienteering: sum of vertex prizes, each vertex once"

    def declare(self) -> Declaration:
        """Vertex prizes collected once; each non-depot vertex visited by at most one UAV.

        The budget row keeps the label of P1's eq. 8; the other rows have generic names.
        """
        return Declaration(objective=(VertexPrize(decay=False),), sharing=VERTEX_ONCE,
                           labels=(("budget", "eq8_budget"),))
