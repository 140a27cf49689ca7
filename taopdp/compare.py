"""Compare formulations and backends on one instance: one row per (formulation, backend).

Every plan is checked by the independent verifier; a pair a backend cannot compile is a row with
status ``unsupported`` and the reason, never a crash. Library function behind ``taopdp compare``.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

from taopdp.backends import get_backend
from taopdp.errors import UnsupportedError
from taopdp.formulations import Formulation
from taopdp.instance import Instance
from taopdp.plan import SolveOptions
from taopdp.strict_json import dumps
from taopdp.verify import verify_plan


@dataclass(frozen=True)
class Row:
    """One solve: what came back and whether the verifier accepts it."""

    formulation: str
    backend: str
    status: str               # optimal | feasible | no_solution | unsupported
    termination: str
    objective: float | None
    bound: float | None
    gap: float | None
    wall_time: float | None
    verifier: str             # ok | N violation(s) | — (no plan)
    message: str


COLUMNS = tuple(Row.__dataclass_fields__)


def compare(instance: Instance, formulations: Sequence[Formulation], backends: Sequence[str],
            options: SolveOptions, on_row: Callable[[Row], None] | None = None) -> list[Row]:
    """Solve ``instance`` with every formulation × backend; ``on_row`` is called after each."""
    rows = []
    for form in formulations:
        for name in backends:
            backend = get_backend(name)
            try:
                res = backend.solve(instance, form, options)
            except UnsupportedError as exc:
                row = Row(form.name, name, "unsupported", "", None, None, None, None, "—", str(exc))
            else:
                verdict = "—"
                if res.plan is not None:
                    v = verify_plan(instance, form, res.plan, res.objective)
                    verdict = "ok" if v.ok else f"{len(v.violations)} violation(s): {v.violations[0]}"
                row = Row(form.name, name, res.status.value, res.termination.value, res.objective, res.bound,
                          res.gap, res.wall_time, verdict, res.message)
            rows.append(row)
            if on_row is not None:
                on_row(row)
    return rows


def to_csv(rows: Sequence[Row]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else v) for k, v in asdict(r).items()})
    return buf.getvalue()


def to_json(rows: Sequence[Row], instance: Instance, options: SolveOptions) -> str:
    doc = {"format": "taopdp-compare", "version": 1, "instance": instance.name,
           "instance_hash": instance.content_hash, "options": asdict(options),
           "rows": [asdict(r) for r in rows]}
    return dumps(doc, indent=1) + "\n"
