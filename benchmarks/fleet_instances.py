"""Fleet-scale instances (issue 10): up to 10 UAVs on several ground-vehicle (GV) lines.

The lines are :func:`taopdp.importers.gv_lines.with_gv_lines`'s (bus-like loops over four
far-apart stops, two UAVs per line in opposite directions; its docstring has the rules).

Run ``python benchmarks/fleet_instances.py`` to (re)write ``taopdp/data/instances/NAME-fleet10.json``
for Anaheim and Chicago-Sketch (seed 0) and their ``instances/`` symlinks; the output is the same
on every run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from taopdp.importers.gv_lines import with_gv_lines
from taopdp.instance import Instance, load_instance, save_instance

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "taopdp" / "data" / "instances"


def fleet_instance(base: Instance, n_lines: int = 5, seed: int = 0) -> Instance:
    """``base`` with ``2 · n_lines`` UAVs on ``n_lines`` GV lines, as shipped."""
    return with_gv_lines(base, n_lines, seed, source="benchmarks/fleet_instances.py")


def ship(inst: Instance) -> None:
    """Write ``inst`` to the package data as ``<name>.json``, link it from ``instances/``, print it."""
    out = SHIPPED / f"{inst.name}.json"
    save_instance(inst, out)
    link = ROOT / "instances" / out.name
    if not link.is_symlink():
        link.symlink_to(Path("..") / "taopdp" / "data" / "instances" / out.name)
    print(out.relative_to(ROOT), "|", inst.description)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    for name in ("anaheim", "chicago-sketch"):
        ship(fleet_instance(load_instance(SHIPPED / f"{name}.json"), seed=args.seed))


if __name__ == "__main__":
    main()
