"""The heuristic backend ``alns``: adaptive large neighbourhood search (issue 10).

- :mod:`.adaptive`: roulette-wheel operator selection with segment scores, annealing acceptance;
- :mod:`.operators`: destroy operators for road graphs, the repair;
- :mod:`.dense`: the numpy engine for prize-only objectives on dense graphs (TOP);
- :mod:`.pool`: the route pool and its set-packing MIP (route recombination);
- :mod:`.backend`: :class:`AlnsBackend`, on the route state, delta evaluators and moves of
  :mod:`taopdp.backends.heuristic`.
"""

from taopdp.backends.alns.backend import AlnsBackend

__all__ = ["AlnsBackend"]
