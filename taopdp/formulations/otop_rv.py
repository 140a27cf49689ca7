"""Arc-based OTOP-RV (paper appendix, eqs. 16–24).

Objective (eq. 16): Σ_(i,j)∈E w_ij q_ij^β with q_ij = 0.5 Σ_k (x_ijk + x_jik) (eq. 20). Edges may
be traversed by several UAVs (repeatable visits); each route is still a simple path (eq. 21).

Reference MILP: compiled from :meth:`OtopRV.declare` by :mod:`taopdp.backends.pyomo_milp`
(``taopdp solve ... -f otop-rv -b highs --export-model rv.lp`` writes it), q^β linearised exactly.
Blocks: ``eq16_objective`` (max Σ_(i,j)∈E w_ij q_ij^β = Σ_pairs (w_ij + w_ji) q_ij^β, since
q_ij = q_ji), ``eq17_leave_start``, ``eq18_enter_end``, ``eq19_flow``, ``eq20_q_def``
(q_ij = 0.5 Σ_k (x_ijk + x_jik), one row per undirected pair), ``eq21_subtour`` (MTZ),
``eq22_budget`` (arrival time at e_k ≤ T_k); eq. 23 (a ≥ 0) and eq. 24 (x binary, over the
network's edges) are variable domains.

Linearisation of q^β: 2 q_ij is an integer in 0 .. N_ij (the most traversals of the pair). As
written, a one-hot selection ``y[p, n]`` (``q_onehot``: Σ_n y = 1, ``q_select``: q = Σ_n (n/2) y)
and the objective Σ_p W_p Σ_n (n/2)^β y[p, n] — exact for every β. In the strengthened variant,
continuous increments ``u[p, n] ∈ [0, 1]`` with q = 0.5 Σ_n u[p, n] (``q_increments``) and
objective Σ_p W_p Σ_n ((n/2)^β − ((n−1)/2)^β) u[p, n]: the increments decrease (β ≤ 1, W ≥ 0), so
the maximiser fills them in order and the value is exactly W q^β at integer 2q.

The strengthened variant also adds ``s_budget``: Σ_(i,j) t_ijk x_ijk ≤ T_k (valid: it is the
route's flight time). Travel times, big-M (M = T_k + max t as written), arc fixing, closed tours
and the strengthened routing cuts as in :mod:`taopdp.backends.pyomo_milp.routing`.
"""

from __future__ import annotations

from taopdp.formulations.base import Formulation
from taopdp.formulations.model import REPEATABLE, Declaration
from taopdp.formulations.terms import RepeatedPairProfit

#: the appendix's equation labels (row role -> block name); eq. 22 bounds the arrival time at e_k
OTOP_RV_LABELS = (("objective", "eq16_objective"), ("leave", "eq17_leave_start"), ("enter", "eq18_enter_end"),
                  ("flow", "eq19_flow"), ("q_def", "eq20_q_def"), ("subtour", "eq21_subtour"),
                  ("arrival_budget", "eq22_budget"))


class OtopRV(Formulation):
    """Open Team Orienteering with Repeatable Visits, arc-based (eqs. 16–24)."""

    name = "otop-rv"
    summary = "arc OTOP-RV: sum of w_ij q_ij^beta, q_ij = visits/2 of the pair, beta = 0.8 (eqs. 16-24)"

    def __init__(self, beta: float = 0.8) -> None:
        self.beta = RepeatedPairProfit(beta).beta          # validates 0 < beta <= 1

    def declare(self) -> Declaration:
        """Eq. 16 as one :class:`RepeatedPairProfit` term; visits are repeatable."""
        return Declaration(objective=(RepeatedPairProfit(beta=self.beta),), sharing=REPEATABLE,
                           labels=OTOP_RV_LABELS)
