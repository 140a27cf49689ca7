"""The heuristic backend ``greedy``, split into route state, delta evaluators, moves and search.

- :mod:`.state`: the problem in compact indices and the route state (counters, lengths);
- :mod:`.evaluators`: one delta evaluator per objective term type, summed;
- :mod:`.moves`: move objects and neighbourhoods (segment replacement, dense node moves, 2-opt,
  route exchanges);
- :mod:`.start`, :mod:`.search`: start plan; construction, local search and the ILS loop;
- :mod:`.acceptance`, :mod:`.perturbation`: the swappable ILS callables;
- :mod:`.backend`: :class:`GreedyBackend`.
"""

from taopdp.backends.heuristic.backend import GreedyBackend

__all__ = ["GreedyBackend"]
