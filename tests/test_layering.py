"""The data flows one way: no top-level package imports one above it."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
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


#: Inside ``pipeline``: what each room may import (besides itself). The data
#: flows synthesis -> sim -> control -> harness -> experiments -> commands -> cli.
PIPELINE_ALLOWED = {
    "synthesis": set(),
    "sim": {"synthesis"},
    "control": {"synthesis", "sim"},
    "harness": {"synthesis", "sim", "control"},
    "experiments": {"synthesis", "sim", "control", "harness"},
    "commands": {"synthesis", "sim", "control", "harness", "experiments"},
    "cli": {"commands"},
}


def _pipeline_imports() -> dict[str, dict[str, set[str]]]:
    base = ROOT / "pipeline"
    found: dict[str, dict[str, set[str]]] = {}
    for path in base.rglob("*.py"):
        rel = path.relative_to(base).parts
        room = rel[0] if len(rel) > 1 else rel[0].removesuffix(".py")
        if room == "__init__":
            continue
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom):
                if node.level == 0 and node.module and node.module.startswith("pipeline."):
                    targets = [node.module.split(".")[1]]
                elif node.level == 0 and node.module == "pipeline":
                    targets = [a.name for a in node.names]
                elif node.level == 2 and node.module:
                    targets = [node.module.split(".")[0]]
            elif isinstance(node, ast.Import):
                targets = [a.name.split(".")[1] for a in node.names if a.name.startswith("pipeline.")]
            for target in targets:
                if target != room:
                    found.setdefault(room, {}).setdefault(target, set()).add(str(path.relative_to(ROOT)))
    return found


def test_pipeline_rooms_import_downwards_only():
    found = _pipeline_imports()
    assert set(found) <= set(PIPELINE_ALLOWED), f"new room(s) {sorted(set(found) - set(PIPELINE_ALLOWED))}: add them to PIPELINE_ALLOWED"
    for room, targets in found.items():
        bad = {t: sorted(files) for t, files in targets.items() if t not in PIPELINE_ALLOWED[room]}
        assert not bad, f"pipeline/{room} imports upwards: {bad}"


def test_pipeline_has_only_rooms_at_top():
    """Modules live in rooms; only the CLI entry point and the package marker sit at the top."""
    top = sorted(p.name for p in (ROOT / "pipeline").glob("*.py"))
    assert top == ["__init__.py", "cli.py"], top
