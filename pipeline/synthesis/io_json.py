"""slugs' JSON strategy text and atomic file writing."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path


def dumps_strategy(strategy: dict) -> str:
    """The explicit strategy as text laid out like slugs' ``--jsonOutput``.

    (``json.loads`` of the result gives back ``strategy``.)
    """
    head = {k: v for k, v in strategy.items() if k not in ("variables", "nodes")}
    parts = ["{" + ",\n ".join(f"{json.dumps(k)}: {json.dumps(v)}" for k, v in head.items()) + ",\n\n"]
    parts.append(f" \"variables\": {json.dumps(strategy['variables'])},\n\n \"nodes\": {{\n")
    items = list(strategy["nodes"].items())
    for n, (key, node) in enumerate(items):
        fields = ",\n".join(f"\t{json.dumps(k)}: {json.dumps(v)}" for k, v in node.items())
        parts.append(f"{json.dumps(key)}: {{\n{fields}\n}}")
        parts.append(",\n\n" if n + 1 < len(items) else "\n\n")
    parts.append("}}\n")
    return "".join(parts)


def write_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and ``os.replace``."""
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
