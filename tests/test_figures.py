"""Figures (issue 9): ``solve --plot`` draws the plan on the road map; grid figures show the
spread of the runs behind each mean (error bars, bands)."""

from __future__ import annotations

import struct

import numpy as np
import pandas as pd
import pytest
from cli_helpers import taopdp

from taopdp.cli import EXIT_BAD_INPUT


def test_solve_plot_draws_the_plan(tmp_path, capsys):
    png = tmp_path / "plan.png"
    code, out, err = taopdp(["solve", "sioux", "--plot", str(png)], capsys)
    assert code == 0, err
    assert "plan drawn in" in out
    w, h = struct.unpack(">II", png.read_bytes()[16:24])
    assert 400 < w < 2000 and 400 < h < 2500


def test_plot_plan_draws_one_arrow_per_move(tmp_path, monkeypatch):
    from taopdp.analysis import plan_figure
    from taopdp.library import load
    from taopdp.library import path as lib_path
    from taopdp.monitoring import plots
    from taopdp.solving import solve_instance

    result, _ = solve_instance(lib_path("sioux"))
    seen = {}
    real_save = plots._save

    def spy(fig, path):
        seen["arrows"] = sum(1 for c in fig.axes[0].texts if getattr(c, "arrow_patch", None) is not None)
        return real_save(fig, path)

    monkeypatch.setattr(plots, "_save", spy)
    plan_figure.plot_plan(load("sioux"), result, tmp_path / "p.png")
    assert seen["arrows"] == sum(len(r.vertices) - 1 for r in result.plan.routes)


def test_solve_plot_needs_png(tmp_path, capsys):
    code, _, err = taopdp(["solve", "sioux", "--plot", str(tmp_path / "p.txt")], capsys)
    assert code == EXIT_BAD_INPUT and "--plot" in err and not (tmp_path / "p.txt").exists()


def test_ci95_is_the_half_width_over_runs():
    from taopdp.analysis.figures import ci95

    t = pd.DataFrame({"coverage_pct": [0, 0, 0, 50], "policy": ["ours"] * 4, "mae": [1.0, 2.0, 3.0, 7.0]})
    h = ci95(t)
    assert h.loc[0, "ours"] == pytest.approx(1.96 * 1.0 / np.sqrt(3))
    assert h.loc[50, "ours"] == 0.0                              # one run: no interval


def test_bar_and_iteration_figures_with_spread(tmp_path):
    from taopdp.analysis.figures import ci95, plot_bar, plot_iterations

    t = pd.DataFrame({"coverage_pct": [0, 0, 50, 50], "policy": ["ours", "ours", "linear", "linear"],
                      "mae": [1.0, 2.0, 3.0, 4.0]})
    piv = t.pivot_table(index="coverage_pct", columns="policy", values="mae", aggfunc="mean")
    assert plot_bar(piv, tmp_path / "b.png", err=ci95(t)).is_file()
    f = pd.DataFrame({"policy": ["ours"] * 3, "coverage_pct": [0.0] * 3, "flight": [0, 1, 2],
                      "mae": [3.0, 2.0, 1.0], "mae_sd": [0.5, 0.4, 0.3]})
    assert plot_iterations(f, tmp_path / "i.png").is_file()
