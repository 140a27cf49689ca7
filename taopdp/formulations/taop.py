"""TAOP: P1 without the decreasing-profit term (eq. 1 with d = 0; constraints eqs. 2–10).

Reference MILP (compiled from the declaration, :mod:`taopdp.backends.pyomo_milp`):
``eq1_objective`` = Σ (w_ij + w_ji) x_ijk, with ``eq2_leave_start``, ``eq3_enter_end``,
``eq4_flow``, ``eq5_pair_once``, ``eq7_subtour``, ``eq8_budget`` and the domains of eqs. 6 and 9;
no z and no eqs. 10–12. Big-M, arc fixing, closed tours and the strengthened variant as in
:mod:`taopdp.formulations.taop_dp`.
"""

from __future__ import annotations

from taopdp.formulations.taop_dp import TaopDP


class Taop(TaopDP):
    """Team Arc Orienteering: collect w_ij + w_ji for each edge pair traversed (eqs. 1–10)."""

    name = "taop"
    summary = "P1 without decay: collect w_ij + w_ji once per traversed edge pair (eqs. 1-10, d = 0)"
    decreasing = False
