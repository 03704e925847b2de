"""The data flows one way: no top-level package imports one above it."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
#: What each top-level package may import (besides itself).
ALLOWED = {
    "dcg": set(),
    "features": {"dcg"},
    "train": {"dcg", "features"},
    "eval": {"dcg"},
    "pipeline": {"dcg", "features", "train", "eval"},
}


def _imports(package: str) -> dict[str, set[str]]:
    found: dict[str, set[str]] = {}
    for path in (ROOT / package).rglob("*.py"):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            for name in names:
                top = name.split(".")[0]
                if top in ALLOWED and top != package:
                    found.setdefault(top, set()).add(str(path.relative_to(ROOT)))
    return found


def test_no_upward_imports():
    for package, allowed in ALLOWED.items():
        bad = {k: v for k, v in _imports(package).items() if k not in allowed}
        assert not bad, f"{package} imports {sorted(bad)} from {sorted(set().union(*bad.values()))}"
