"""Seeded random instances with the original benchmark's distributions.

The original benchmark's generator (its evaluate.py; docs/background.md §3): for map
size M, every UAV's speed is drawn uniformly from {10, 15, 30}; each target has integer
``x, y = randint(1, M) - M/2`` (the depot is at (0, 0)), reward ``randint(1, 10)`` and service
time ``randint(5, 30)``, bounds inclusive; ``T_max = M / 15``.

etop draws them with ``numpy.random.default_rng(seed)`` (PCG64, identical on every platform) in
this order: K speeds, then n values each of x, y, reward, service.

Generated suites (:data:`GENERATED_SUITES`; :mod:`etop.suites` registers them with the Chao
benchmark's): ``small``, ``medium`` and ``large`` hold 10 instances each, ``<scale>-00`` to
``<scale>-09``, where instance i of a scale uses seed ``SUITE_SEED_BASE[scale] + i``.

Tight companion suites ``medium-tight`` and ``large-tight`` hold the same instances (same seeds)
with T_max multiplied by 0.6 and 0.5. With the paper's T_max a good plan collects every target
on most medium and all large instances, so their gaps say little. The factors were chosen by
``benchmarks/measure_tight.py`` (exact solver, 5 s per instance): at these factors the exact
solver's upper bound is below the total reward on 10/10 instances of each suite, i.e. every
plan must leave reward uncollected (the best known plans leave at least 1.7 % of the total on
medium-tight and 8.5 % on large-tight), while every target stays reachable alone by some UAV
except on medium-tight-00. At 0.7 (medium) and 0.6 (large) the bound still equalled the total
on 3/10 and 6/10 instances.

Scale studies go beyond the paper with ``xl`` (30 UAVs, 300 targets, M = 30000) and ``xxl``
(50 UAVs, 1000 targets, M = 50000): the paper's map grows as 1000 x K, and T_max = M / 15 as
in the paper. With that T_max the ``best`` heuristic collects every target of xl and xxl
instances within 3 s, so ``xl-tight`` and ``xxl-tight`` halve T_max as large-tight does (then
it collects about 85 % and 67 % of the total reward of an xl and an xxl instance).
"""


from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from etop.errors import EtopError
from etop.instance import Instance
from etop.solvers import check_seed


@dataclass(frozen=True)
class Scale:
    num_uavs: int
    num_targets: int
    map_size: float

    @property
    def tmax(self) -> float:
        return self.map_size / 15


SCALES: dict[str, Scale] = {
    "small": Scale(5, 30, 5000),
    "medium": Scale(10, 60, 10000),
    "large": Scale(15, 90, 15000),
    # Scale studies beyond the paper: its map grows as 1000 x K and T_max stays M / 15.
    "xl": Scale(30, 300, 30000),
    "xxl": Scale(50, 1000, 50000),
}

SPEED_CHOICES = (10.0, 15.0, 30.0)

#: Seed of instance ``<scale>-00``; instance i uses base + i.
SUITE_SEED_BASE = {"small": 1000, "medium": 2000, "large": 3000, "xl": 4000, "xxl": 5000}

SUITE_SIZE = 10


#: Largest sizes :func:`generate` accepts. Generating takes memory linear in K + n, but every
#: use of an instance (a distance matrix, a solver's travel times) grows as n^2: at 100 000
#: targets one float64 matrix is already 80 GB, far beyond any method here. The caps turn a
#: typo such as ``--targets 1000000000`` into an error instead of an allocation the machine
#: cannot serve, while leaving every size that can be solved or evaluated.
MAX_TARGETS = 100_000
MAX_UAVS = 10_000
#: Coordinates are integers up to M/2; below 1e12 they and their differences stay exact in
#: float64 and squared distances stay far from overflow.
MAX_MAP_SIZE = 1e12


@dataclass(frozen=True)
class GeneratedSuite:
    """A named list of generated instances ``<name>-00`` ..: ``scale`` distributions, seeds
    base..base+size-1, T_max multiplied by ``tmax_factor``."""

    name: str
    scale: str
    seed_base: int
    size: int = SUITE_SIZE
    tmax_factor: float = 1.0

    def members(self) -> list[str]:
        """The instance names, ``<name>-00`` to ``<name>-<size-1>``."""
        return [f"{self.name}-{i:02d}" for i in range(self.size)]

    def instance(self, member: str) -> Instance:
        """One member by name; EtopError when ``member`` is not in this suite."""
        members = self.members()
        if member not in members:
            raise EtopError(f"suite {self.name!r} holds {members[0]} .. {members[-1]}; "
                            f"no {member!r}")
        index = members.index(member)
        instance = generate(self.scale, self.seed_base + index, name=member)
        if self.tmax_factor != 1.0:
            instance = instance.replace(tmax=instance.tmax * self.tmax_factor)
        return instance


GENERATED_SUITES: dict[str, GeneratedSuite] = {
    **{scale: GeneratedSuite(scale, scale, SUITE_SEED_BASE[scale]) for scale in SCALES},
    "medium-tight": GeneratedSuite("medium-tight", "medium", SUITE_SEED_BASE["medium"],
                                   tmax_factor=0.6),
    "large-tight": GeneratedSuite("large-tight", "large", SUITE_SEED_BASE["large"],
                                  tmax_factor=0.5),
    "xl-tight": GeneratedSuite("xl-tight", "xl", SUITE_SEED_BASE["xl"], tmax_factor=0.5),
    "xxl-tight": GeneratedSuite("xxl-tight", "xxl", SUITE_SEED_BASE["xxl"], tmax_factor=0.5),
}


def _count(value: int | None, default: int, what: str, low: int, high: int) -> int:
    """``value`` (or ``default``) as an int in [low, high]; EtopError otherwise."""
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise EtopError(f"{what} is {value!r}, expected an integer")
    if not low <= value <= high:
        raise EtopError(f"{what} is {value}, expected {low} to {high}")
    return int(value)


def _real(value: float | None, what: str) -> float | None:
    """``value`` as a finite float (None stays None); EtopError otherwise."""
    if value is None:
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise EtopError(f"{what} is {value!r}, expected a number") from None
    if not math.isfinite(number):
        raise EtopError(f"{what} is {number}, expected a finite number")
    return number


def generate(scale: str = "small", seed: int | None = 0, *, num_uavs: int | None = None,
             num_targets: int | None = None, map_size: float | None = None,
             tmax: float | None = None, name: str | None = None) -> Instance:
    """One random instance of ``scale`` (a key of :data:`SCALES`), any field overridable.

    ``tmax`` defaults to ``map_size / 15``. Raises :class:`EtopError`, before anything is
    allocated, for an unknown scale, a non-integer count, ``num_uavs`` outside 1..MAX_UAVS,
    ``num_targets`` outside 0..MAX_TARGETS, ``map_size`` not finite or outside
    2..MAX_MAP_SIZE, or ``tmax`` not finite and > 0.
    """
    check_seed(seed)
    if scale not in SCALES:
        raise EtopError(f"unknown scale {scale!r}; choose one of {', '.join(SCALES)}")
    base = SCALES[scale]
    K = _count(num_uavs, base.num_uavs, "num_uavs", 1, MAX_UAVS)
    n = _count(num_targets, base.num_targets, "num_targets", 0, MAX_TARGETS)
    M = _real(map_size, "map_size")
    M = base.map_size if M is None else M
    if not 2 <= M <= MAX_MAP_SIZE:
        raise EtopError(f"map_size is {M:g}, expected 2 to {MAX_MAP_SIZE:g}")
    T = _real(tmax, "tmax")
    T = M / 15 if T is None else T
    if T <= 0:
        raise EtopError(f"tmax is {T:g}, expected > 0")
    rng = np.random.default_rng(seed)
    speeds = rng.choice(np.array(SPEED_CHOICES), size=K)
    high = int(M)
    x = rng.integers(1, high, size=n, endpoint=True) - M / 2
    y = rng.integers(1, high, size=n, endpoint=True) - M / 2
    reward = rng.integers(1, 10, size=n, endpoint=True)
    service = rng.integers(5, 30, size=n, endpoint=True)
    return Instance(name=name or f"{scale}-seed{seed}", depot=(0.0, 0.0), x=x, y=y,
                    reward=reward, service=service, speeds=speeds, tmax=T)
