"""TAOP-DP: the paper's single-flight model P1 (eqs. 1–12).

Objective (eq. 1): Σ_(i,j)∈E Σ_k ((w_ij + w_ji) x_ijk − (d_ij + d_ji) z_ijk), d = w / c, where
z_ijk is the time UAV k finishes edge (i, j), measured from the start of the flight (eqs. 11–12).

Reference MILP: compiled from :meth:`TaopDP.declare` by :mod:`taopdp.backends.pyomo_milp`
(``taopdp solve ... -b highs --export-model p1.lp`` writes it). Blocks, one per paper equation:

* ``eq1_objective``: max Σ_(i,j)∈E Σ_k ((w_ij + w_ji) x_ijk − (d_ij + d_ji) z_ijk), with
  w_ji = d_ji = 0 when (j, i) is not an edge; d = w / c.
* ``eq2_leave_start``, ``eq3_enter_end``: Σ_i x_(s_k,i,k) = 1, Σ_i x_(i,e_k,k) = 1.
* ``eq4_flow``: flow conservation at l ∉ {s_k, e_k}.
* ``eq5_pair_once``: Σ_k (x_ijk + x_jik) ≤ 1, one row per undirected pair {i, j} (the rows for
  (i, j) and (j, i) of the paper are identical).
* eq. 6 (a ≥ 0), eq. 9 (x binary), eq. 10 (z ≥ 0): variable domains of ``a``, ``x``, ``z``.
* ``eq7_subtour``: MTZ a_ik + t_ijk − a_jk ≤ M (1 − x_ijk).
* ``eq8_budget``: Σ_(i,j) t_ijk x_ijk ≤ T_k.
* ``eq11_z_lower``: z_ijk ≥ a_ik + t_ijk − M (1 − x_ijk).
* ``eq12_z_upper``: z_ijk ≤ M x_ijk.

t_ijk = length_ij / speed_k. As written, M = T_k + max_(i,j) t_ijk for every row of UAV k. Arcs
entering s_k and leaving e_k are fixed to 0 (safe, DESIGN §4). A UAV with s_k = e_k ends at a sink
copy of s_k (arrival ``a_end[k]``) so that MTZ does not forbid the return, and may stay at s_k
(``stay[k]`` in eqs. 2–3; route ``(s_k,)``); see :mod:`taopdp.backends.pyomo_milp.routing`.

The strengthened variant adds shortest-path bounds on ``a``, arc elimination, per-arc big-M, at
most one entry per vertex and UAV, and for the decay term (same optimum) the time-flow cuts
``s_z_min`` (z_ijk ≥ (lb_i + t_ijk) x_ijk) and ``s_time_flow`` (at every vertex l ≠ e_k,
Σ_j z_ljk − Σ_i z_ilk ≥ Σ_j t_ljk x_ljk; the plan's own times satisfy it with equality). Eq. 11
uses M = ub_i + t_ijk, eq. 12 uses min(ub_i + t_ijk, ub_j).
"""

from __future__ import annotations

from taopdp.formulations.base import Formulation
from taopdp.formulations.model import PAIR_ONCE, Declaration
from taopdp.formulations.terms import PairProfit

#: the paper's equation labels of P1's rows (row role -> block name of the reference MILP)
P1_LABELS = (("objective", "eq1_objective"), ("leave", "eq2_leave_start"), ("enter", "eq3_enter_end"),
             ("flow", "eq4_flow"), ("pair_once", "eq5_pair_once"), ("subtour", "eq7_subtour"),
             ("budget", "eq8_budget"), ("z_lower", "eq11_z_lower"), ("z_upper", "eq12_z_upper"))


class TaopDP(Formulation):
    """Team Arc Orienteering with Decreasing Profits (P1, eqs. 1–12)."""

    name = "taop-dp"
    summary = "P1: team arc orienteering, profit w_ij + w_ji minus decay (d_ij + d_ji)·z_ijk (eqs. 1-12)"
    #: whether the pair profit decays with the finish time z (eq. 1); ``False`` gives TAOP
    decreasing = True

    def declare(self) -> Declaration:
        """Eq. 1 as one :class:`PairProfit` term; eq. 5 as the pair-once sharing rule."""
        return Declaration(objective=(PairProfit(decay=self.decreasing),), sharing=PAIR_ONCE, labels=P1_LABELS)
