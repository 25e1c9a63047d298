"""etop's adaptive large neighbourhood search, as small pluggable parts.

* :mod:`.state`: :class:`SearchData` (the instance as arrays) and :class:`SearchState` (a plan);
* :mod:`.kernels`: compiled route primitives (times, insertion, exchange, 2-opt, or-opt);
* :mod:`.squeeze`: serving a target no slack holds by moving others (penalised descent);
* :mod:`.operators`: destroy and repair operators and the local search;
* :mod:`.criteria`: acceptance and stopping criteria;
* :mod:`.alns`: the driver, :class:`ALNS`;
* :mod:`.solver`: the registered ``alns`` / ``best`` method.

A researcher recombines them from Python::

    from etop.heuristics.search import ALNS, SearchData, SearchState, operators, criteria
    data = SearchData.from_instance(instance)
    state = SearchState.from_routes(data, [[] for _ in range(instance.num_uavs)])
    operators.ratio_insertion(data, state, rng)
    search = ALNS([operators.related_removal, my_destroy], [operators.ratio_insertion])
    outcome = search.iterate(data, state, criteria.HillClimbing(),
                             criteria.MaxIterations(1000), rng)
    outcome.best.plan()
"""

from .alns import ALNS, SearchOutcome
from .state import SearchData, SearchState

__all__ = ["ALNS", "SearchData", "SearchOutcome", "SearchState"]
