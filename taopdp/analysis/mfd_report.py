"""Files of an MFD study: averages and errors (CSV, Markdown), the three MFD plots, hysteresis plots."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from taopdp.analysis.figures import _color, _plt, _save
from taopdp.analysis.hysteresis import PEAKS, PLANES, study_loops
from taopdp.analysis.mfd import PLOTS, MFDSeries, MFDStudy, evaluate_fit, fit
from taopdp.instance import atomic_write_text
from taopdp.strict_json import dumps

AXIS = {"flow": "average flow (veh / 10 min)", "density": "average density (veh / km)",
        "speed": "average speed (m / s)"}
LABELS = {"ours": "Our Model", "linear": "Linear Info", "noinfo": "No Info", "otop-rv": "OTOP-RV",
          "otop-rv-100": "OTOP-RV, 100 % coverage", "expected-error": "Expected Error"}
#: Time-of-day windows of the hysteresis plots: the peak windows of the loop areas.
HYSTERESIS = PEAKS


def _label(x: str) -> str:
    if x in LABELS:
        return LABELS[x]
    name, _, pct = x.rpartition("-")
    if name in LABELS and pct.replace(".", "").isdigit():
        return f"{LABELS[name]}, {pct} % coverage"
    return x


def averages_csv(study: MFDStudy) -> str:
    """One row per interval: time, truth and each reconstruction's flow, density, speed."""
    t = study.truth
    cols = ["interval", "t_s", "clock_h", "analysed"] + [f"truth_{q}" for q in ("flow", "density", "speed")]
    for lab in study.estimates:
        cols += [f"{lab}_{q}" for q in ("flow", "density", "speed")]
    lines = [",".join(cols)]
    for n in range(len(t.t)):
        vals = [str(n), f"{t.t[n]:g}", f"{t.clock_h[n]:.4f}", str(int(study.window[n]))]
        for s in (t, *study.estimates.values()):
            vals += ["" if not math.isfinite(s[q][n]) else f"{s[q][n]:.6g}"
                     for q in ("flow", "density", "speed")]
        lines.append(",".join(vals))
    return "\n".join(lines) + "\n"


ERROR_COLUMNS = ["label", "intervals", "rmse_flow", "rmse_density", "rmse_speed", "nrmse_flow",
                 "nrmse_density", "nrmse_speed", "fit_rmse_flow_density", "fit_rmse_speed_density",
                 "fit_rmse_flow_speed",
                 "q_max_truth", "q_max_estimate", "k_c_truth", "k_c_estimate"]


def errors_csv(study: MFDStudy) -> str:
    lines = [",".join(ERROR_COLUMNS)]
    for e in study.errors:
        lines.append(",".join(str(e[c]) if c in ("label", "intervals") else
                              (f"{e[c]:.6g}" if math.isfinite(e[c]) else "")  # missing: empty cell
                              for c in ERROR_COLUMNS))
    return "\n".join(lines) + "\n"


def errors_markdown(study: MFDStudy) -> str:
    h = study.config.get("skip_hours", 0)
    n = study.errors[0]["intervals"]

    def f(x: float) -> str:
        return "n/a" if not math.isfinite(x) else f"{x:.3f}"

    out = [f"**MFD error vs. ground truth** ({n} intervals, first {h:g} h skipped; "
           "n/a: the two series share no x range)",
           "",
           "| model | RMSE flow (veh/10 min) | RMSE density (veh/km) | RMSE speed (m/s) | "
           "fit RMSE q–k | fit RMSE v–k | fit RMSE q–v |",
           "|---|---|---|---|---|---|---|"]
    for e in study.errors:
        out.append(f"| {_label(e['label'])} | " + " | ".join(
            f(e[c]) for c in ("rmse_flow", "rmse_density", "rmse_speed", "fit_rmse_flow_density",
                              "fit_rmse_speed_density", "fit_rmse_flow_speed")) + " |")
    return "\n".join(out) + "\n"


def loops_markdown(study: MFDStudy) -> str:
    """Loop areas (:mod:`taopdp.analysis.hysteresis`) of the truth and each reconstruction, with the
    reconstruction's relative error, and the truth's speed drop at the peaks."""
    lp = study_loops(study)

    def f(x: float, pct: bool = False) -> str:
        if not math.isfinite(x):
            return "n/a"
        return f"{100 * x:+.0f} %" if pct else f"{x:.2f}"

    keys = [f"{peak}_{plane}" for peak, _, _ in PEAKS for plane, _, _ in PLANES]
    heads = [f"{peak} {'q–k' if plane == 'flow_density' else 'v–k'} ({h0:g}–{h1:g} h)"
             for peak, h0, h1 in PEAKS for plane, _, _ in PLANES]
    out = ["**Hysteresis loop areas** (clockwise-positive shoelace area of the closed network "
           "trajectory in each peak window, analysed intervals only; q–k in (veh/10 min)·(veh/km), "
           "v–k in (m/s)·(veh/km); in brackets: error relative to the ground truth)",
           "",
           "| model | " + " | ".join(heads) + " |",
           "|---|" + "---|" * len(keys)]
    for row in lp["areas"]:
        cells = [f(row[k]) + ("" if row["label"] == "truth" else f" ({f(row[k + '_rel_error'], True)})")
                 for k in keys]
        out.append(f"| {'ground truth' if row['label'] == 'truth' else _label(row['label'])} | "
                   + " | ".join(cells) + " |")
    d = lp["speed_drop"]
    out += ["", f"Ground-truth network speed: {f(d['free_flow_speed'])} m/s at night (0–5 h); lowest "
            + "; ".join(f"{peak} {f(d[peak + '_min_speed'])} m/s ({f(-d[peak + '_drop'], True)})"
                        for peak, _, _ in PEAKS) + "."]
    if "speed_drop_space_mean" in lp:
        d = lp["speed_drop_space_mean"]
        out += ["", f"Space-mean network speed (vehicle-km / vehicle-hours): {f(d['free_flow_speed'])} m/s at "
                "night; lowest " + "; ".join(f"{peak} {f(d[peak + '_min_speed'])} m/s "
                                            f"({f(-d[peak + '_drop'], True)})" for peak, _, _ in PEAKS) + "."]
    return "\n".join(out) + "\n"


def loops_csv(study: MFDStudy) -> str:
    """One row per series: its loop areas and (reconstructions) relative errors."""
    rows = study_loops(study)["areas"]
    cols = list(rows[-1])
    lines = [",".join(cols)]
    for r in rows:
        lines.append(",".join(str(r[c]) if c == "label" else
                              ("" if c not in r or not math.isfinite(r[c]) else f"{r[c]:.6g}") for c in cols))
    return "\n".join(lines) + "\n"


def plot_mfd(study: MFDStudy, xq: str, yq: str, model: str, path: Path, main: str = "ours") -> Path:
    """One panel per baseline: ground truth, ``main`` (our model) and the baseline, with fitted curves."""
    plt = _plt()
    truth = study.truth_window()
    base = [lab for lab in study.estimates if lab != main] or [main]
    order = ["otop-rv", "otop-rv-100", "linear", "noinfo"]
    base.sort(key=lambda b: order.index(b) if b in order else len(order))
    ncol = 2 if len(base) > 1 else 1
    nrow = math.ceil(len(base) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 4.0 * nrow), squeeze=False)
    xs = np.linspace(np.nanmin(truth[xq]) if np.isfinite(truth[xq]).any() else 0,
                     np.nanmax(truth[xq]) if np.isfinite(truth[xq]).any() else 1, 100)
    letters = "abcdefghij"
    for k, (ax, b) in enumerate(zip(axes.flat, base, strict=False)):
        series = [("truth", truth, "black")]
        if main in study.estimates:
            series.append((main, study.estimate_window(main), _color(main, 0)))
        if b != main:
            series.append((b, study.estimate_window(b), _color(b, k + 1)))
        for lab, s, col in series:
            ax.scatter(s[xq], s[yq], s=9, color=col, alpha=0.7,
                       label="ground truth" if lab == "truth" else _label(lab))
            c = fit(s[xq], s[yq], model)
            if np.all(np.isfinite(c)):
                ax.plot(xs, evaluate_fit(c, xs, model), "--", color=col, lw=1)
        ax.set_xlabel(AXIS[xq])
        ax.set_ylabel(AXIS[yq])
        ax.set_title(f"({letters[k]}) {_label(b)}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(base):]:
        ax.set_visible(False)
    fig.suptitle(f"MFD: {yq} vs. {xq} — ground truth, our model and baselines (dashed: fits)")
    fig.tight_layout()
    return _save(fig, path)


def plot_hysteresis(study: MFDStudy, path: Path, label: str = "ours") -> Path:
    """Flow–density points coloured by time of day, morning and afternoon windows, truth and ``label``."""
    plt = _plt()
    rows = [("ground truth", study.truth)]
    if label in study.estimates:
        rows.append((_label(label), study.estimates[label]))
    fig, axes = plt.subplots(len(rows), len(HYSTERESIS), figsize=(5.6 * len(HYSTERESIS), 4.2 * len(rows)),
                             squeeze=False, sharex="col", sharey="col", layout="constrained")
    for j, (part, h0, h1) in enumerate(HYSTERESIS):
        sc = None
        for i, (name, s) in enumerate(rows):
            ax = axes[i, j]
            m = study.window & (s.clock_h >= h0) & (s.clock_h < h1)
            w: MFDSeries = s.window(m)
            ax.plot(w.density, w.flow, "-", color="0.7", lw=0.8, zorder=1)
            sc = ax.scatter(w.density, w.flow, c=w.clock_h, cmap="viridis", vmin=h0, vmax=h1, s=16, zorder=2)
            if len(w.t) > 1:
                ax.annotate("", xy=(w.density[-1], w.flow[-1]), xytext=(w.density[-2], w.flow[-2]),
                            arrowprops={"arrowstyle": "->", "color": "0.3"})
            ax.set_title(f"{name}: {part} ({h0:g}–{h1:g} h)", fontsize=9)
            ax.set_xlabel(AXIS["density"])
            ax.set_ylabel(AXIS["flow"])
            ax.grid(alpha=0.3)
        if sc is not None:
            fig.colorbar(sc, ax=axes[:, j], label="time of day (h)", shrink=0.8)
    fig.suptitle("MFD hysteresis (flow vs. density, coloured by time of day)")
    return _save(fig, path)


def mfd_json(study: MFDStudy) -> str:
    """``mfd.json``: config and errors as strict JSON; an error that does not exist (e.g. a fit RMSE
    when the two series share no x range) is ``null`` with the reason in ``null_reasons``."""
    errors, reasons = [], {}
    for e in study.errors:
        row = {}
        for k, v in e.items():
            if isinstance(v, np.generic):
                v = v.item()
            if isinstance(v, float) and not math.isfinite(v):
                reasons[k] = ("the two series share no x range" if k.startswith("fit_rmse")
                              else "no interval with a finite value in both series")
                v = None
            row[k] = v
        errors.append(row)
    loops = study_loops(study)
    for row in [*loops["areas"], loops["speed_drop"], *([loops["speed_drop_space_mean"]]
                                                         if "speed_drop_space_mean" in loops else [])]:
        for k, v in row.items():
            if isinstance(v, float) and not math.isfinite(v):
                reasons[k] = ("the ground truth's loop area is 0" if k.endswith("rel_error")
                              else "no interval with a defined speed in the window")
                row[k] = None
    doc = {"config": study.config, "errors": errors, "loops": loops}
    if reasons:
        doc["null_reasons"] = reasons
    return dumps(doc, indent=1, default=float) + "\n"


def write_mfd_outputs(study: MFDStudy, outdir: str | Path, figures: bool = True) -> dict[str, Path]:
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths: dict[str, Path] = {}
    for name, key, text in (("mfd-averages.csv", "averages_csv", averages_csv(study)),
                            ("mfd-errors.csv", "errors_csv", errors_csv(study)),
                            ("mfd-errors.md", "errors_md", errors_markdown(study)),
                            ("mfd-loops.md", "loops_md", loops_markdown(study)),
                            ("mfd-loops.csv", "loops_csv", loops_csv(study)),
                            ("mfd.json", "json", mfd_json(study))):
        atomic_write_text(out / name, text)
        paths[key] = out / name
    if figures:
        for name, xq, yq, model in PLOTS:
            paths[f"{name}_png"] = plot_mfd(study, xq, yq, model, out / f"mfd-{name.replace('_', '-')}.png")
        paths["hysteresis_png"] = plot_hysteresis(study, out / "mfd-hysteresis.png")
    return paths

