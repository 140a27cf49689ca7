"""Tables of the 24-h daily closed-loop runs (docs/live.md) -> summary.json and summary.md.

Reads, beside this file: the run JSONs of ``taopdp run --live`` (``NAME.json``, or ``NAME.json.gz``
under ``before-parking-stops/`` and ``before-let-in/``), the ``/usr/bin/time -v`` output of each run
(``logs/NAME.log``; CPU time, where kept) and ``cost.json`` (``cost.py``: plain sumo and the recording run).

Usage: .venv/bin/python results/live-daily/summarise.py
"""

import gzip
import json
import re
import statistics
from pathlib import Path

HERE = Path(__file__).resolve().parent
SIM_HOURS = 26.0   # 2 h warm-up + 24 h of flights
RUNS = {"timetable": "timetable", "live": "live", "delays-timetable": "delays-timetable",
        "delays-live": "delays-live", "before let-in: delays-live": "before-let-in/delays-live",
        "before: timetable": "before-parking-stops/timetable", "before: live": "before-parking-stops/live"}


def _cpu(log: Path) -> float | None:
    if not log.is_file():
        return None
    text = log.read_text()
    user = float(re.search(r"User time \(seconds\): ([\d.]+)", text).group(1))
    system = float(re.search(r"System time \(seconds\): ([\d.]+)", text).group(1))
    return round(user + system, 1)


def _run(stem: str) -> dict | None:
    path = HERE / f"{stem}.json"
    if path.is_file():
        d = json.loads(path.read_text())
    elif path.with_suffix(".json.gz").is_file():
        d = json.loads(gzip.decompress(path.with_suffix(".json.gz").read_bytes()))
    else:
        return None
    lv, meets = d["live"], d["live"]["meetings"]
    waits = [m["wait_s"] for m in meets if m["wait_s"] is not None]
    late = [m["late_s"] for m in meets if m["late_s"] is not None]
    changes = lv["changes"]
    scheduled = {(m["leg"], m["uav"]): m["timetable_vertex"] for m in meets}
    first = [(f["leg"], u["id"], u["end"]) for f in d["flights"] if f["segment"] == 0 for u in f["uavs"]]
    cpu = _cpu(path.parent / "logs" / f"{path.name[:-5]}.log")
    return {"predictor": lv["predictor"]["name"], "delays": len(lv["simulation"]["delays"]),
            "legs": len({m["leg"] for m in meets}), "flights": len(d["flights"]), "changes": len(changes),
            "reroutes": sum(1 for c in changes if c.get("applied")),
            "leg_starts_off_timetable": sum(1 for h, u, end in first if end != scheduled[h, u]),
            "meetings_off_timetable": sum(1 for m in meets if m["vertex"] != m["timetable_vertex"]),
            "meetings": len(meets), "missed": len(lv["missed"]), "let_in": len(lv.get("let_in", [])),
            "undetermined": sum(1 for m in meets if m["missed"] is None),
            "wait_mean_s": round(statistics.mean(waits), 1), "wait_max_s": round(max(waits), 1),
            "late_count": sum(1 for x in late if x > 0), "late_max_s": round(max(late), 1),
            "mae": round(d["summary"]["mae"], 4), "wall_s": round(d["summary"]["wall_time"], 1), "cpu_s": cpu}


def main() -> None:
    runs = {k: r for k, stem in RUNS.items() if (r := _run(stem)) is not None}
    cost = json.loads((HERE / "cost.json").read_text())
    (HERE / "summary.json").write_text(json.dumps({"runs": runs, "cost": cost}, indent=1) + "\n")
    rows = ["| run | bus delays | flights | changes / reroutes | off timetable: leg starts / meetings | missed "
            "| mean / max UAV wait | buses late / max lateness | MAE | wall s | CPU s |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, r in runs.items():
        cpu = r["cpu_s"] if r["cpu_s"] is not None else "–"
        rows.append(f"| {name} | {r['delays']} | {r['flights']} | {r['changes']} / {r['reroutes']} | "
                    f"{r['leg_starts_off_timetable']} / {r['meetings_off_timetable']} of {r['meetings']} | "
                    f"{r['missed']} | {r['wait_mean_s']:g} / {r['wait_max_s']:g} s | {r['late_count']} / "
                    f"{r['late_max_s']:g} s | {r['mae']:.4f} | {r['wall_s']:g} | {cpu} |")
    rows += ["", "| run (26 simulated h) | wall s | CPU s | CPU s per simulated h | CPU / plain sumo |",
             "|---|---|---|---|---|"]
    base = cost["plain_sumo"]["cpu_s"]
    for label, r in [("plain `sumo`", cost["plain_sumo"]),
                     ("recording run (`simulate run`, 0.5-h segments)", cost["recording_run"]),
                     ("`run --live`, timetable", runs["timetable"]), ("`run --live`, live", runs["live"])]:
        rows.append(f"| {label} | {r['wall_s']:g} | {r['cpu_s']:g} | {r['cpu_s'] / SIM_HOURS:.2f} | "
                    f"{r['cpu_s'] / base:.2f} |")
    (HERE / "summary.md").write_text("\n".join(rows) + "\n")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
