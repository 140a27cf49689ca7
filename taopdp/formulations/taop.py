"""TAOP: P1 without the decreasing-profit term (eq. 1 with d = 0; constraints eqs. 2–10)."""

from __future__ import annotations

from taopdp.formulations.taop_dp import TaopDP


class Taop(TaopDP):
    """Team Arc Orienteering: collect w_ij + w_ji for each edge pair traversed (eqs. 1–10)."""

    name = "taop"
    summary = "P1 without decay: collect w_ij + w_ji once per traversed edge pair (eqs. 1-10, d = 0)"
    decreasing = False
