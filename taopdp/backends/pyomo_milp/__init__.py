"""The reference MILP of any declaration, compiled to Pyomo and solved by HiGHS or a Pyomo solver.

* :mod:`~taopdp.backends.pyomo_milp.compiler` — ``compile_model(data, variant)``: routing rows,
  sharing rows, one block per objective term, the objective; row names from the declaration's
  labels (the paper's equation numbers of the shipped formulations).
* :mod:`~taopdp.backends.pyomo_milp.routing` — routing rows (eqs. 2–4, 6–9) and their
  conventions (big-M, closed tours, strengthened bounds), reading the plan from x.
* :mod:`~taopdp.backends.pyomo_milp.terms` — sharing rows and the term compilers.
* :mod:`~taopdp.backends.pyomo_milp.solvers` — the ``highs`` and ``pyomo:NAME`` backends.
"""

from taopdp.backends.pyomo_milp.compiler import build_model, compile_model
from taopdp.backends.pyomo_milp.solvers import SOLVER_OPTIONS, HighsBackend, PyomoBackend, export_model

__all__ = ["SOLVER_OPTIONS", "HighsBackend", "PyomoBackend", "build_model", "compile_model", "export_model"]
