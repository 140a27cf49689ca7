"""Compile a :class:`~taopdp.formulations.model.Declaration` into a Pyomo MILP (the reference model).

One model for every declaration, built in this order: the routing rows of the route structure
(:mod:`~taopdp.backends.pyomo_milp.routing`: eqs. 2–4, 6–9 of P1), the rows of the sharing rule,
one block of variables and rows per objective term
(:mod:`~taopdp.backends.pyomo_milp.terms`), and the objective: the sum of the terms'
expressions. ``variant`` is ``"as-written"`` (the paper's rows, one big-M per UAV) or
``"strengthened"`` (same optimum, stronger LP).

Row names come from the declaration's ``labels`` (role -> name, the paper's equation labels of a
shipped formulation, e.g. ``("pair_once", "eq5_pair_once")``); a role without a label gets the
generic name of :data:`GENERIC`. The role ``arrival_budget`` selects the budget row: with it, the
flight budget is the arrival time at e_k (OTOP-RV eq. 22, a_(e_k) ≤ T_k, plus the travel-time row
as the strengthened cut ``s_budget``); without it, the travel-time row ``budget`` (P1 eq. 8,
Σ_(i,j) t_ijk x_ijk ≤ T_k). ``taopdp solve ... -b highs --export-model model.lp`` writes the
compiled model with these names.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from taopdp.backends.problem import ProblemData
from taopdp.backends.pyomo_milp.routing import VARIANTS, Model, build_routing, pyomo_env
from taopdp.backends.pyomo_milp.terms import COMPILERS, add_sharing

if TYPE_CHECKING:
    import pyomo.environ as pyo

    from taopdp.formulations.model import Declaration
    from taopdp.instance import Instance

#: row role -> block name used when the declaration labels no such row
GENERIC = {
    "objective": "objective", "leave": "leave_start", "enter": "enter_end", "flow": "flow",
    "subtour": "subtour", "budget": "budget", "pair_once": "pair_once", "z_lower": "z_lower",
    "z_upper": "z_upper", "q_def": "q_def", "visit_def": "visit_def", "visit_once": "visit_once",
}
#: every role a declaration may label
ROLES = frozenset(GENERIC) | {"arrival_budget"}


def row_names(declaration: Declaration) -> dict[str, str]:
    """Role -> block name: the declaration's labels over the generic names."""
    labels = dict(declaration.labels)
    unknown = sorted(set(labels) - ROLES)
    if unknown:
        raise ValueError(f"unknown row role(s) {', '.join(unknown)} in the declaration's labels; "
                         f"roles: {', '.join(sorted(ROLES))}")
    return {**GENERIC, **labels}


def compile_model(data: ProblemData, variant: str = "as-written") -> pyo.ConcreteModel:
    """The reference MILP of ``data.declaration`` on ``data.instance``."""
    if variant not in VARIANTS:
        raise ValueError(f"model variant must be one of {', '.join(VARIANTS)}, got {variant!r}")
    pyo = pyomo_env()
    decl = data.declaration
    mod = Model(pyo.ConcreteModel(name=data.instance.name), data, variant == "strengthened", row_names(decl))
    build_routing(mod)
    add_sharing(mod)
    parts = [COMPILERS[type(term)](mod, term) for term in decl.objective]
    expr = parts[0] if len(parts) == 1 else sum(parts)
    setattr(mod.m, mod.labels["objective"], pyo.Objective(
        expr=expr, sense=pyo.maximize, doc=" + ".join(t.describe() for t in decl.objective)))
    return mod.m


def build_model(instance: Instance, declaration: Declaration, variant: str = "as-written") -> pyo.ConcreteModel:
    """:func:`compile_model` from an instance and a declaration (builds the problem data)."""
    return compile_model(ProblemData.build(instance, declaration), variant)

