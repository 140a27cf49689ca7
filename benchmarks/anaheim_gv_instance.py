"""The second city's study instance (issue 12): ``anaheim-gv-c1800``, 4 UAVs on 2 GV lines of Anaheim.

The first two GV lines of ``anaheim-fleet10`` (``254-51-102-376`` and ``70-392-238-51``, two UAVs
per line in opposite directions; :func:`fleet_instances.fleet_instance`, seed 0), with the decay of
the paper-reproduction studies, c = T_h = 1800 s (``docs/ambiguities.md``), on the TNTP Anaheim
network of ``instances/anaheim.json`` (UAVs at 1000 m/min, budget T_h = 1800 s, as Sioux Falls).
``docs/second-city.md`` describes it.

Run ``python benchmarks/anaheim_gv_instance.py`` to (re)write
``taopdp/data/instances/anaheim-gv-c1800.json`` and its ``instances/`` symlink; the output is the
same on every run.
"""

from __future__ import annotations

from dataclasses import replace

from fleet_instances import SHIPPED, fleet_instance, ship

from taopdp.instance import Instance, load_instance

NAME = "anaheim-gv-c1800"
#: GV lines (two UAVs each) and the decay constant c (s)
LINES, DECAY = 2, 1800.0


def anaheim_gv() -> Instance:
    """Anaheim with 4 UAVs on the first 2 GV lines of ``anaheim-fleet10`` and c = 1800 s."""
    base = replace(load_instance(SHIPPED / "anaheim.json"), decay=DECAY)
    inst = fleet_instance(base, n_lines=LINES, seed=0)
    desc = (f"{inst.description} (the first {LINES} lines of anaheim-fleet10; c = T_h, the "
            "paper-reproduction reading of docs/ambiguities.md): the second city of the static "
            "study, docs/second-city.md")
    return replace(inst, name=NAME, description=desc)


def main() -> None:
    ship(anaheim_gv())


if __name__ == "__main__":
    main()
