"""Named suites and instance names: one registry for generated suites and the Chao benchmark.

A suite is a name and an ordered list of member instance names; each member can be built
alone. :data:`SUITES` holds the generated suites (``small``, ``medium``, ``large``, ``xl``,
``xxl`` and their ``-tight`` companions; :mod:`etop.generator`) and the Chao TOP benchmark
(``chao-1`` .. ``chao-7``, one per set, and ``chao`` for all 387; :mod:`etop.chao`), in that
order. Every place that turns a name into instances (the library, the CLI, batches, reports)
goes through this module.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Protocol

from etop.chao import CHAO_SUITES
from etop.errors import EtopError
from etop.generator import GENERATED_SUITES
from etop.instance import Instance
from etop.io import load_instance


class Suite(Protocol):
    """What the registry needs of a suite."""

    @property
    def name(self) -> str:
        """The suite's name, its key in :data:`SUITES`."""
        ...

    def members(self) -> list[str]:
        """The member instance names, in the suite's order."""
        ...

    def instance(self, member: str) -> Instance:
        """One member by name; EtopError when it is not a member."""
        ...


SUITES: dict[str, Suite] = {**GENERATED_SUITES, **CHAO_SUITES}

NAME_FORMS = ("a suite member name such as 'small-03' or 'medium-tight-09', or a Chao TOP "
              "instance name such as 'p4.2.a'")


def _unknown_suite(name: str) -> EtopError:
    return EtopError(f"unknown suite {name!r}; choose one of {', '.join(SUITES)}")


def suite(name: str) -> list[Instance]:
    """The instances of a named suite (see :data:`SUITES`), in the suite's order."""
    if name not in SUITES:
        raise _unknown_suite(name)
    spec = SUITES[name]
    return [spec.instance(member) for member in spec.members()]


@cache
def _home_suites() -> dict[str, str]:
    """Every member name and the first suite in :data:`SUITES` order that holds it."""
    home: dict[str, str] = {}
    for name, spec in SUITES.items():
        for member in spec.members():
            home.setdefault(member, name)
    return home


def suite_of(instance_name: str) -> str | None:
    """The suite an instance name belongs to, or None: ``medium-tight`` for
    ``medium-tight-03``, ``chao-4`` for ``p4.2.a`` (a set's suite before ``chao``)."""
    return _home_suites().get(instance_name)


def suite_instance(name: str) -> Instance:
    """One suite member by its name, e.g. ``"small-03"`` or ``"p4.2.a"``."""
    home = suite_of(name)
    if home is not None:
        return SUITES[home].instance(name)
    near = SUITES.get(name.rpartition("-")[0])
    if near is not None:  # e.g. medium-10: that suite's error says which members it has
        return near.instance(name)
    raise EtopError(f"{name!r} is not {NAME_FORMS}")


def resolve_instance(text: str) -> Instance:
    """The instance ``text`` names: a file (etop JSON, or a Chao TOP ``.txt``) when one exists
    at that path, else a suite member or Chao instance name (see :func:`suite_instance`).

    Raises EtopError naming the accepted forms when ``text`` is none of them.
    """
    path = Path(text)
    if path.exists():
        return load_instance(text)
    if path.suffix in (".json", ".txt") or len(path.parts) > 1:
        raise EtopError(f"{text}: no such file")  # (a path, not a name)
    try:
        return suite_instance(text)
    except EtopError as exc:
        raise EtopError(f"{text}: no such file, and {exc}") from None
