"""The floors of the design: etop/ is the ground floor; models/ and heuristics/ import only
etop (and third-party libraries), never each other; no module touches global random state."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FORBIDDEN = {
    "etop": ("etop.models", "etop.heuristics"),
    "models": ("etop.heuristics",),
    "heuristics": ("etop.models",),
}


def imported_modules(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.extend(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.append(node.module)
    return names


@pytest.mark.parametrize("floor", sorted(FORBIDDEN))
def test_floors(floor):
    for path in sorted((ROOT / floor).rglob("*.py")):
        for name in imported_modules(path):
            for forbidden in FORBIDDEN[floor]:
                assert not (name == forbidden or name.startswith(forbidden + ".")), (
                    f"{path.relative_to(ROOT)} imports {name}")


def test_no_global_random_state():
    """Randomness flows from a seeded numpy Generator; the legacy-class adapter is the one
    documented exception (it must seed the global state such code reads)."""
    for floor in FORBIDDEN:
        for path in sorted((ROOT / floor).rglob("*.py")):
            text = path.read_text(encoding="utf-8")
            calls = [token for token in ("np.random.seed", "np.random.rand", "random.random(",
                                         "np.random.randint", "np.random.choice(")
                     if token in text]
            if path.name == "solvers.py":
                calls = [c for c in calls if c != "np.random.seed"]
            assert not calls, f"{path.relative_to(ROOT)} uses {calls}"
            assert "import random\n" not in text or path.name == "solvers.py", path
