"""TOP-DP: node-based Team Orienteering with Decreasing Profits.

The node model the paper's TAOP-DP is derived from: prize p_i of a vertex collected at arrival
time a_i is worth p_i − (p_i / c)·a_i (c = the instance's decay constant); each vertex other
than a start/end is visited by at most one UAV; routes are simple paths within the budget. This
module is a declaration only: every backend solves it from its terms.
"""

from __future__ import annotations

from taopdp.formulations.base import Formulation
from taopdp.formulations.model import VERTEX_ONCE, Declaration
from taopdp.formulations.terms import VertexPrize


class TopDP(Formulation):
    """Team Orienteering with prizes on vertices that decay linearly in the arrival time."""

    name = "top-dp"
    summary = "node-based team orienteering with decreasing profits: p_i - (p_i/c) a_i, each vertex once"

    def declare(self) -> Declaration:
        """One :class:`VertexPrize` term with decay; the vertex-once sharing rule."""
        return Declaration(objective=(VertexPrize(decay=True),), sharing=VERTEX_ONCE)
