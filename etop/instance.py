"""The ETOP instance: a depot, targets with reward and service time, UAVs with speeds, T_max.

Vertex ids follow the paper: 0 is the depot, targets are 1..n. When an end point is set
(classic TOP), it is vertex n+1 of the distance matrix and every non-empty route's time
includes the last leg to it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from etop.errors import EtopError

#: Vertex pairs per block of rows when :attr:`Instance.dist` is built.
_DIST_BLOCK_ENTRIES = 1 << 21


def _entry(name: str, index: int) -> str:
    """How an error names entry ``index`` of field ``name``: targets by id (1-based, as in
    routes), UAVs by index (0-based, as in plans), other fields as ``name[index]``."""
    if name in ("x", "y", "reward", "service"):
        return f"target {index + 1}: {name}"
    if name == "speeds":
        return f"UAV {index}: speed"
    return f"{name}[{index}]"


def _frozen(values: Sequence[float] | np.ndarray, name: str) -> np.ndarray:
    try:
        array = np.array(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise EtopError(f"{name}: expected a list of numbers ({exc})") from None
    for index, value in enumerate(array):
        if not math.isfinite(value):
            raise EtopError(f"{_entry(name, index)} is {value}, expected a finite number")
    array.setflags(write=False)
    return array


def _point(value: Sequence[float], name: str) -> tuple[float, float]:
    point = _frozen(value, name)
    if point.size != 2:
        raise EtopError(f"{name}: expected [x, y], got {point.size} numbers")
    return float(point[0]), float(point[1])


def _check_scale(instance: Instance) -> None:
    """EtopError when distances or flight times of the instance would overflow float64.

    Finite coordinates such as 1e300 still give infinite distances (their squares overflow),
    and an infinite leg time would make every plan look infeasible or every bound infinite.
    """
    xs = [instance.depot[0], *instance.x] + ([instance.end[0]] if instance.end else [])
    ys = [instance.depot[1], *instance.y] + ([instance.end[1]] if instance.end else [])
    span = math.hypot(max(xs) - min(xs), max(ys) - min(ys))
    with np.errstate(over="ignore"):
        longest_leg = np.float64(span) ** 2
    if not math.isfinite(span) or not math.isfinite(longest_leg):
        raise EtopError(f"coordinates span {span:g} map units: distances overflow; rescale "
                        "the instance")
    slowest = float(instance.speeds.min())
    if not math.isfinite(span / slowest):
        raise EtopError(f"coordinates span {span:g} map units and the slowest speed is "
                        f"{slowest:g}: flight times overflow; rescale the instance")


@dataclass(frozen=True, eq=False)
class Instance:
    """An immutable ETOP instance.

    Arrays are float64 and read-only. ``x``, ``y``, ``reward`` and ``service`` have one entry per
    target, index ``i - 1`` for target id ``i``; ``speeds`` has one entry per UAV (0-based).
    Time units are those of ``tmax``; a leg of distance d flown by UAV k takes ``d / speeds[k]``.

    Raises :class:`etop.EtopError` naming the field and index of the first invalid value:
    non-finite numbers, speed <= 0, reward < 0, service < 0, tmax <= 0, no UAV, lengths
    that do not match, or coordinates so far apart that distances or flight times overflow.
    """

    name: str
    depot: tuple[float, float]
    x: np.ndarray
    y: np.ndarray
    reward: np.ndarray
    service: np.ndarray
    speeds: np.ndarray
    tmax: float
    end: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.name, str):
            raise EtopError(f"name: expected a string, got {type(self.name).__name__}")
        set_(self, "depot", _point(self.depot, "depot"))
        if self.end is not None:
            set_(self, "end", _point(self.end, "end"))
        for field_name in ("x", "y", "reward", "service", "speeds"):
            set_(self, field_name, _frozen(getattr(self, field_name), field_name))
        n = self.x.size
        for field_name in ("y", "reward", "service"):
            size = getattr(self, field_name).size
            if size != n:
                raise EtopError(f"{field_name}: has {size} entries but x has {n}")
        if self.speeds.size < 1:
            raise EtopError("speeds: at least one UAV is needed (K >= 1)")
        for field_name, low, strict in (("speeds", 0.0, True), ("reward", 0.0, False),
                                        ("service", 0.0, False)):
            values = getattr(self, field_name)
            bad = np.flatnonzero(values <= low) if strict else np.flatnonzero(values < low)
            if bad.size:
                i = int(bad[0])
                sign = ">" if strict else ">="
                raise EtopError(f"{_entry(field_name, i)} is {values[i]:g}, expected {sign} 0")
        try:
            tmax = float(self.tmax)
        except (TypeError, ValueError):
            raise EtopError(f"tmax: expected a number, got {self.tmax!r}") from None
        if not math.isfinite(tmax) or tmax <= 0:
            raise EtopError(f"tmax is {tmax:g}, expected a finite number > 0")
        set_(self, "tmax", tmax)
        _check_scale(self)

    # ---- sizes ---------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of targets (ids 1..n)."""
        return int(self.x.size)

    @property
    def num_uavs(self) -> int:
        """Number of UAVs K."""
        return int(self.speeds.size)

    @property
    def total_reward(self) -> float:
        return float(self.reward.sum())

    @property
    def has_integer_rewards(self) -> bool:
        return bool(np.all(self.reward == np.round(self.reward)))

    @property
    def reward_unit(self) -> float:
        """The greatest common divisor of the rewards when they are integers (every plan's
        reward is a multiple of it, so a bound may be rounded down to one; 1.0 when every
        reward is 0), else 0.0."""
        if not self.has_integer_rewards:
            return 0.0
        return float(np.gcd.reduce(np.abs(self.reward).astype(np.int64))) or 1.0

    @property
    def tolerance(self) -> float:
        """Absolute slack that absorbs float rounding in the time test (1e-9 * tmax)."""
        return 1e-9 * self.tmax

    @property
    def max_route_time(self) -> float:
        """The longest feasible route time, the evaluator's test: ``tmax + tolerance``."""
        return self.tmax + self.tolerance

    @property
    def build_limit(self) -> float:
        """The route time a method builds against: ``tmax + tolerance / 2``.

        A method sums a route's leg and service times in its own order, which can differ from
        the evaluator's sum by a few units in the last place of tmax; the half of the
        tolerance it leaves unused absorbs that, so every route it accepts passes the
        evaluator. Every method uses this one limit (one time model, one tolerance rule).
        """
        return self.tmax + self.tolerance / 2

    # ---- derived matrices (cached; the instance is immutable) ------------------------------
    @cached_property
    def points(self) -> np.ndarray:
        """Coordinates, shape (n+1, 2), or (n+2, 2) with the end point as row n+1."""
        rows = [np.array([self.depot]), np.column_stack([self.x, self.y])]
        if self.end is not None:
            rows.append(np.array([self.end]))
        points = np.vstack(rows)
        points.setflags(write=False)
        return points

    @cached_property
    def dist(self) -> np.ndarray:
        """Euclidean distances between vertices, float64 (V, V), indexed by vertex id.

        Filled a block of rows at a time, so building it needs little memory beyond the
        matrix itself (for n = 5000 that is 200 MB; (V, V) difference arrays would add as
        much again, each).
        """
        size = self.points.shape[0]
        dist = np.empty((size, size))
        rows = max(1, _DIST_BLOCK_ENTRIES // max(size, 1))
        for first in range(0, size, rows):
            dist[first:first + rows] = self._distances(slice(first, first + rows))
        dist.setflags(write=False)
        return dist

    def _distances(self, rows: slice) -> np.ndarray:
        """Rows ``rows`` of :attr:`dist`, computed (the same numbers as the matrix's)."""
        x, y = self.points[:, 0], self.points[:, 1]
        dx = x[rows, None] - x[None, :]
        dy = y[rows, None] - y[None, :]
        return np.sqrt(dx * dx + dy * dy)

    @cached_property
    def uav_class(self) -> np.ndarray:
        """Speed-class index of every UAV, shape (K,), into :meth:`speed_classes` order."""
        classes = np.empty(self.num_uavs, dtype=np.int64)
        for c, (_, uavs) in enumerate(self.speed_classes()):
            classes[uavs] = c
        classes.setflags(write=False)
        return classes

    @cached_property
    def class_speeds(self) -> np.ndarray:
        """Speed of every speed class, shape (C,), in :meth:`speed_classes` order."""
        speeds = np.array([speed for speed, _ in self.speed_classes()])
        speeds.setflags(write=False)
        return speeds

    @cached_property
    def class_travel_time(self) -> np.ndarray:
        """Leg flight times per speed class, shape (C, V, V): ``dist / class_speeds[c]``.

        UAV k flies ``class_travel_time[uav_class[k]]``. Travel times depend only on the
        speed, so this holds C matrices, not K (the paper's generator has at most 3 speeds);
        still, on thousands of targets prefer computing legs as ``dist[i, j] / speeds[k]``
        on demand (the same numbers) over building it.
        """
        times = self.dist[None, :, :] / self.class_speeds[:, None, None]
        times.setflags(write=False)
        return times

    def leg_times(self, uav: int) -> np.ndarray:
        """UAV ``uav``'s (V, V) leg flight times: a view of :attr:`class_travel_time`."""
        return self.class_travel_time[self.uav_class[uav]]

    @cached_property
    def service_with_depot(self) -> np.ndarray:
        """Service time by vertex id (0 for the depot and the end point)."""
        values = np.concatenate([[0.0], self.service, [0.0] if self.end is not None else []])
        values.setflags(write=False)
        return values

    @cached_property
    def reward_with_depot(self) -> np.ndarray:
        """Reward by vertex id (0 for the depot and the end point)."""
        values = np.concatenate([[0.0], self.reward, [0.0] if self.end is not None else []])
        values.setflags(write=False)
        return values

    @cached_property
    def reachable(self) -> np.ndarray:
        """Bool array (K, n): UAV k can serve target i+1 alone within tmax.

        Needs only the depot's (and the end point's) distances, computed here, so that
        ``etop show`` on thousands of targets does not build :attr:`dist`."""
        n, speeds = self.n, self.speeds[:, None]
        times = self._distances(slice(0, 1))[:, 1 : n + 1] / speeds + self.service[None, :]
        if self.end is not None:
            # dist is symmetric to the bit: (a - b)^2 == (b - a)^2.
            times = times + self._distances(slice(n + 1, n + 2))[:, 1 : n + 1] / speeds
        mask = times <= self.max_route_time
        mask.setflags(write=False)
        return mask

    @property
    def reachable_reward(self) -> float:
        """Total reward of the targets some UAV can reach: a valid upper bound."""
        return float(self.reward[self.reachable.any(axis=0)].sum())

    def speed_classes(self) -> list[tuple[float, list[int]]]:
        """UAVs grouped by equal speed: ``[(speed, [uav indices]), ...]`` by first appearance."""
        classes: dict[float, list[int]] = {}
        for k, speed in enumerate(self.speeds):
            classes.setdefault(float(speed), []).append(k)
        return list(classes.items())

    # ---- conversions -----------------------------------------------------------------------
    def replace(self, **changes) -> Instance:
        """A copy with some fields changed (validated again)."""
        fields = {name: getattr(self, name) for name in
                  ("name", "depot", "x", "y", "reward", "service", "speeds", "tmax", "end")}
        fields.update(changes)
        return Instance(**fields)

    @classmethod
    def from_arrays(cls, speeds: Sequence[float], targets: Sequence[Sequence[float]],
                    time_lim: float, name: str = "arrays") -> Instance:
        """Build from the original benchmark's arrays.

        ``targets`` is the (n+1) x 4 array ``[x, y, reward, service]`` whose row 0 is the depot.
        """
        table = np.asarray(targets, dtype=np.float64)
        if table.ndim != 2 or table.shape[1] != 4 or table.shape[0] < 1:
            raise EtopError(f"targets: expected an (n+1) x 4 array, got shape {table.shape}")
        return cls(name=name, depot=(table[0, 0], table[0, 1]), x=table[1:, 0],
                   y=table[1:, 1], reward=table[1:, 2], service=table[1:, 3],
                   speeds=speeds, tmax=time_lim)

    def to_arrays(self) -> tuple[np.ndarray, np.ndarray, float]:
        """The original benchmark's ``(vehicles_speed, targets, time_lim)``; see from_arrays."""
        table = np.zeros((self.n + 1, 4))
        table[0, :2] = self.depot
        table[1:] = np.column_stack([self.x, self.y, self.reward, self.service])
        return np.array(self.speeds), table, self.tmax

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Instance):
            return NotImplemented
        return (self.name == other.name and self.depot == other.depot and self.end == other.end
                and self.tmax == other.tmax
                and all(np.array_equal(getattr(self, f), getattr(other, f))
                        for f in ("x", "y", "reward", "service", "speeds")))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"Instance({self.name!r}, K={self.num_uavs}, n={self.n}, tmax={self.tmax:g}"
                + (", with end point)" if self.end is not None else ")"))
