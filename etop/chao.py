"""The classic TOP benchmark of Chao, Golden & Wasil (1996), shipped with etop as package data.

All 387 instances of sets 1 to 7 live in ``etop/data/top_chao/`` (provenance in its
``SOURCE.md``), with the best-known values of Kim, Li & Lim (2013) in
``kim2013_best_known.csv``. An instance is named after its file: ``p<set>.<UAVs>.<letter>``,
e.g. ``p4.2.a`` (set 4, 2 UAVs). Classic TOP is the special case of the extended problem with
every speed 1, no service time and a fixed end point every route must reach
(docs/background.md §1).

Suites ``chao-1`` .. ``chao-7`` hold one set each, ``chao`` all of them, in the sets' natural
order (``p4.2.a`` .. ``p4.2.t``, ``p4.3.a`` .. ``p4.4.t``). Files are read when an instance is
asked for, never at import.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from functools import cache
from importlib import resources
from importlib.resources.abc import Traversable

from etop.errors import EtopError
from etop.instance import Instance
from etop.io import parse_chao

#: The folder of each set, as in the original distribution (``Set_<points>_234``).
SET_FOLDERS: dict[int, str] = {1: "Set_32_234", 2: "Set_21_234", 3: "Set_33_234",
                               4: "Set_100_234", 5: "Set_66_234", 6: "Set_64_234",
                               7: "Set_102_234"}

BEST_KNOWN_FILE = "kim2013_best_known.csv"


def data_folder() -> Traversable:
    """The packaged benchmark folder (``etop/data/top_chao``)."""
    return resources.files("etop") / "data" / "top_chao"


def _natural_key(name: str) -> tuple[int, int, str]:
    set_number, uavs, letter = name.removeprefix("p").split(".")
    return int(set_number), int(uavs), letter


@cache
def _files() -> dict[str, tuple[int, Traversable]]:
    """Every instance name with its set and file, in natural order (listing only, no reads)."""
    found = {}
    for set_number, folder in SET_FOLDERS.items():
        for entry in (data_folder() / folder).iterdir():
            if entry.name.endswith(".txt"):
                found[entry.name.removesuffix(".txt")] = (set_number, entry)
    return dict(sorted(found.items(), key=lambda item: _natural_key(item[0])))


def _entry(name: str) -> tuple[int, Traversable]:
    try:
        return _files()[name]
    except KeyError:
        raise EtopError(f"{name!r} is not a Chao TOP instance name such as 'p4.2.a' "
                        "(p<set 1-7>.<UAVs 2-4>.<letter>)") from None


def is_instance_name(name: str) -> bool:
    """Whether ``name`` is one of the 387 instances."""
    return name in _files()


def names(set_number: int | None = None) -> list[str]:
    """The instance names of one set (1 to 7), or of all sets, in natural order."""
    if set_number is not None and set_number not in SET_FOLDERS:
        raise EtopError(f"Chao set {set_number!r} does not exist; the sets are 1 to 7")
    return [name for name, (number, _) in _files().items()
            if set_number is None or number == set_number]


def set_number(name: str) -> int:
    """The set (1 to 7) of an instance, e.g. 4 for ``p4.2.a``."""
    return _entry(name)[0]


def load(name: str) -> Instance:
    """The instance ``name`` (e.g. ``"p4.2.a"``), read from the package data."""
    entry = _entry(name)[1]
    return parse_chao(entry.read_text(encoding="utf-8"), name, where=f"Chao instance {name}")


@cache
def _best_known() -> dict[str, float]:
    text = (data_folder() / BEST_KNOWN_FILE).read_text(encoding="utf-8")
    return {row["instance"]: float(row["best_known"]) for row in csv.DictReader(io.StringIO(text))}


def best_known(name: str) -> float:
    """The best-known total reward of an instance (Kim, Li & Lim 2013): a feasible value, not a
    certified optimum, so a proven optimum is at least this much."""
    _entry(name)
    return _best_known()[name]


@dataclass(frozen=True)
class ChaoSuite:
    """A named suite of Chao instances: one set (``set_number``), or all sets when None."""

    name: str
    set_number: int | None = None

    def members(self) -> list[str]:
        """The instance names, in natural order."""
        return names(self.set_number)

    def instance(self, member: str) -> Instance:
        """One member by name; EtopError when ``member`` is not in this suite."""
        members = self.members()
        if member not in members:
            raise EtopError(f"suite {self.name!r} holds {members[0]} .. {members[-1]}; "
                            f"no {member!r}")
        return load(member)


CHAO_SUITES: dict[str, ChaoSuite] = {
    **{f"chao-{number}": ChaoSuite(f"chao-{number}", number) for number in SET_FOLDERS},
    "chao": ChaoSuite("chao"),
}
