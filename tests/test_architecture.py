"""The floors of the design: etop/ is the ground floor; models/ and heuristics/ import only
etop (and third-party libraries), never each other; the modules form no import cycle, even
through imports inside functions; no module touches global random state."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Source folder -> the package it installs as (pyproject's package-dir).
PACKAGES = {"etop": "etop", "models": "etop.models", "heuristics": "etop.heuristics"}
FORBIDDEN = {
    "etop": ("etop.models", "etop.heuristics"),
    "models": ("etop.heuristics",),
    "heuristics": ("etop.models",),
}
#: numpy.random names that make or type a seeded Generator (no global state).
SEEDED_RANDOM = {"default_rng", "Generator", "SeedSequence", "BitGenerator", "PCG64"}
#: The one documented use of global random state: the adapter for classes written for the
#: original benchmark seeds the states such code reads (etop/solvers.py, original_style).
GLOBAL_RANDOM_ALLOWED = {("etop/solvers.py", "random.seed"), ("etop/solvers.py",
                                                                "np.random.seed")}


def module_name(path: Path) -> str:
    relative = path.relative_to(ROOT).with_suffix("")
    parts = [PACKAGES[relative.parts[0]], *relative.parts[1:]]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def source_files() -> list[Path]:
    return sorted(path for folder in PACKAGES for path in (ROOT / folder).rglob("*.py"))


def imported_modules(path: Path) -> list[str]:
    """Every module ``path`` imports, at any depth (inside functions too), relative imports
    resolved; ``from package import name`` also counts ``package.name``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    here = module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(package[: len(package) - node.level + 1]) if node.level else ""
            module = ".".join(filter(None, [base, node.module]))
            names.append(module)
            names.extend(f"{module}.{alias.name}" for alias in node.names)
    return names


@pytest.mark.parametrize("floor", sorted(FORBIDDEN))
def test_floors(floor):
    for path in sorted((ROOT / floor).rglob("*.py")):
        for name in imported_modules(path):
            for forbidden in FORBIDDEN[floor]:
                assert not (name == forbidden or name.startswith(forbidden + ".")), (
                    f"{path.relative_to(ROOT)} imports {name}")


def test_no_import_cycles():
    """A cycle hidden behind an import inside a function is still a cycle: modules that
    need each other want their shared part in a module of its own. The package
    ``__init__`` files, which re-export their modules, are left out."""
    modules = {module_name(path): path for path in source_files()
               if path.name != "__init__.py"}
    graph = {name: sorted({m for m in imported_modules(path) if m in modules and m != name})
             for name, path in modules.items()}
    state: dict[str, str] = {}

    def visit(name: str, trail: list[str]) -> None:
        state[name] = "open"
        for target in graph[name]:
            if state.get(target) == "open":
                cycle = trail[trail.index(target):] + [target]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if target not in state:
                visit(target, [*trail, target])
        state[name] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])


def _dotted(node: ast.AST) -> str:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return f"{_dotted(node.value)}.{node.attr}"
    return ""


def global_random_uses(source: str, relative: str) -> list[str]:
    """``random.x`` of the standard library and ``np.random.x`` / ``numpy.random.x`` other
    than the seeded Generator API, however they are imported, in the ``source`` of the file
    at ``relative`` (a path from the repository root)."""
    tree = ast.parse(source)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module in ("random", "numpy.random"):
            found += [f"{node.module}.{alias.name}" for alias in node.names
                      if node.module == "random" or alias.name not in SEEDED_RANDOM]
        elif isinstance(node, ast.Attribute):
            dotted = _dotted(node)
            head, _, attr = dotted.rpartition(".")
            if head == "random" or (head in ("np.random", "numpy.random")
                                    and attr not in SEEDED_RANDOM):
                found.append(dotted)
    return [use for use in found if (relative, use) not in GLOBAL_RANDOM_ALLOWED]


def test_no_global_random_state():
    """Randomness flows from a seeded numpy Generator passed down from the run's seed."""
    uses = {}
    for path in source_files():
        relative = path.relative_to(ROOT).as_posix()
        uses[relative] = global_random_uses(path.read_text(encoding="utf-8"), relative)
    assert {path: found for path, found in uses.items() if found} == {}


def test_the_random_state_check_sees_every_form():
    sample = ("import random\nimport numpy as np\nfrom numpy.random import rand\n"
              "a = random.random()\nb = np.random.randint(3)\nrandom.seed(1)\n"
              "c = np.random.default_rng(1).random()\n")
    assert sorted(global_random_uses(sample, "etop/sample.py")) == [
        "np.random.randint", "numpy.random.rand", "random.random", "random.seed"]
    assert sorted(global_random_uses(sample, "etop/solvers.py")) == [
        "np.random.randint", "numpy.random.rand", "random.random"]
