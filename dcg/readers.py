"""Every input file is read here, once, with the same checks and limits.

The readers of worlds, configs, corpora, specs, station files and model
directories all go through this module, so a hostile or damaged file gets the
same clear error wherever it is read, naming the file (and line or byte
offset), never a traceback, a hang or a memory blow-up:

* **size**: a file larger than :func:`max_input_bytes` (64 MiB unless the
  environment variable ``DCG_MAX_INPUT_BYTES`` says otherwise) is refused before
  it is read; a device or pipe that never ends is cut off at the same size;
* **encoding**: text must be UTF-8 (a byte-order mark is allowed); a bad byte is
  reported with its offset, line and column;
* **YAML**: parsed with libyaml's ``CSafeLoader`` when PyYAML was built with it
  (about 30 times faster than the pure-Python ``SafeLoader``, the fallback);
  a key given twice in one mapping is refused with both lines (YAML itself
  keeps the last silently); aliases may not form cycles and may not expand the
  document beyond :data:`MAX_YAML_NODES` nodes (the "billion laughs" bomb);
  nesting deeper than :data:`MAX_NESTING` is refused;
* **JSON**: the same size, encoding and nesting limits, and duplicate keys refused;
* **.npz arrays**: each member's header is checked against the bytes the
  archive really holds before anything is allocated (a truncated file or a
  header claiming 10^12 elements is refused); no pickles.

Output paths are checked before the work starts (:func:`check_output_file`,
:func:`check_output_dir`): a directory where a file is expected, a parent that
is a file, a path that cannot be created.
"""

from __future__ import annotations

import gc
import json
import math
import os
import re
import stat
import zipfile
import zlib
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .errors import DCGError, ModelError

#: Default size limit of one input file (bytes); ``DCG_MAX_INPUT_BYTES`` overrides it.
DEFAULT_MAX_INPUT_BYTES = 64 * 2**20
MAX_INPUT_ENV = "DCG_MAX_INPUT_BYTES"
#: Deepest nesting of YAML/JSON collections (the project's own files nest at most ~6).
MAX_NESTING = 100
#: Most YAML nodes a document may have once its aliases are expanded.
MAX_YAML_NODES = 2_000_000

#: The YAML loader: libyaml's when PyYAML has it.
BaseYAMLLoader: type = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class YAMLLoader(BaseYAMLLoader):  # type: ignore[misc]
    """The safe loader, reading ``1e-4`` as the number YAML 1.2 says it is (PyYAML follows YAML 1.1,
    which wants ``1.0e-4``, and would hand ``tol: 1e-4`` on as the string "1e-4")."""


YAMLLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"))
_MERGE_TAG = "tag:yaml.org,2002:merge"


class InputFileError(DCGError):
    """An input file that cannot be read safely: too large, not UTF-8, too deep, malformed.

    ``path`` and ``line`` (1-based, when known) say where; ``detail`` is the message
    without the location.
    """

    def __init__(self, message: str, *, path: str = "", line: int | None = None, detail: str = ""):
        super().__init__(message)
        self.path = path
        self.line = line
        self.detail = detail or message


class OutputPathError(DCGError):
    """An output path that cannot be written: a directory, under a file, not creatable."""


def _raise(error: type[Exception], path: Any, detail: str, line: int | None = None) -> Exception:
    where = f"{path}:{line}" if line is not None else f"{path}"
    message = f"{where}: {detail}"
    if isinstance(error, type) and issubclass(error, InputFileError):
        return error(message, path=str(path), line=line, detail=detail)
    return error(message)


def max_input_bytes() -> int:
    """The size limit of one input file: ``$DCG_MAX_INPUT_BYTES`` or 64 MiB."""
    raw = os.environ.get(MAX_INPUT_ENV, "").strip()
    if not raw:
        return DEFAULT_MAX_INPUT_BYTES
    try:
        value = int(raw)
    except ValueError:
        raise InputFileError(f"{MAX_INPUT_ENV}={raw!r}: must be a whole number of bytes") from None
    if value < 1:
        raise InputFileError(f"{MAX_INPUT_ENV}={raw!r}: must be positive")
    return value


def _megabytes(n: int) -> str:
    return f"{n / 2**20:.1f} MiB"


# --- bytes and text ---------------------------------------------------------------------
def read_bytes(path: str | os.PathLike[str], *, what: str = "input", error: type[Exception] = InputFileError,
               limit: int | None = None) -> bytes:
    """The bytes of a file, refusing a missing file, a directory and anything over the size limit."""
    p = Path(path)
    limit = max_input_bytes() if limit is None else limit
    try:
        st = p.stat()
    except FileNotFoundError:
        raise _raise(error, p, f"cannot read {what} file: not found") from None
    except OSError as e:
        raise _raise(error, p, f"cannot read {what} file: {e.strerror or e}") from None
    if stat.S_ISDIR(st.st_mode):
        raise _raise(error, p, f"is a directory; expected a {what} file")
    too_big = (f"{what} file is larger than the limit of {_megabytes(limit)}; split it, or raise "
               f"the limit with the environment variable {MAX_INPUT_ENV} (bytes)")
    if st.st_size > limit:
        raise _raise(error, p, too_big.replace("is larger", f"is {_megabytes(st.st_size)}, larger"))
    try:
        with open(p, "rb") as fh:
            data = fh.read(limit + 1)     # a pipe or device reports no size: read at most the limit
    except OSError as e:
        raise _raise(error, p, f"cannot read {what} file: {e.strerror or e}") from None
    if len(data) > limit:
        raise _raise(error, p, too_big)
    return data


def decode_utf8(data: bytes, path: str | os.PathLike[str], *, what: str = "input",
                error: type[Exception] = InputFileError) -> str:
    """``data`` as UTF-8 text (a leading byte-order mark dropped); a bad byte is named by offset and line."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        column = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise _raise(error, path, f"{what} file is not UTF-8 text: byte 0x{data[e.start]:02x} at offset "
                                  f"{e.start} (line {line}, column {column}) is not valid UTF-8; "
                                  f"save the file as UTF-8", line) from None


def read_text(path: str | os.PathLike[str], *, what: str = "input", error: type[Exception] = InputFileError,
              limit: int | None = None) -> str:
    """A UTF-8 text file, with :func:`read_bytes`' and :func:`decode_utf8`'s checks."""
    return decode_utf8(read_bytes(path, what=what, error=error, limit=limit), path, what=what, error=error)


# --- YAML -------------------------------------------------------------------------------
def _line(node: yaml.Node) -> int | None:
    mark = getattr(node, "start_mark", None)
    return None if mark is None else mark.line + 1


def check_yaml_node(root: yaml.Node, source: str, error: type[Exception] = InputFileError,
                    what: str = "YAML") -> None:
    """Refuse duplicate keys, alias cycles, alias bombs and deep nesting in a composed document.

    One iterative walk over the node graph: an alias is the same node object
    as its anchor, so a collection's expanded size and depth are memoised per
    node (scalars, most of a document, are counted where they are met).
    """
    scalar, mapping = yaml.ScalarNode, yaml.MappingNode
    if type(root) is scalar:
        return
    memo: dict[int, tuple[int, int]] = {}          # id(collection) -> (expanded size, depth)
    on_path: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        if type(node) is mapping:
            kids = [c for pair in node.value for c in pair]
        else:
            kids = node.value
        if done:
            on_path.discard(key)
            size, depth = 1, 1
            for c in kids:
                if type(c) is scalar:
                    size += 1
                else:
                    cs, cd = memo[id(c)]
                    size += cs
                    depth = max(depth, cd + 1)
            memo[key] = (size, depth)
            if size > MAX_YAML_NODES:
                raise _raise(error, source, f"the {what} expands to more than {MAX_YAML_NODES:,} values "
                                            "through its aliases (*name); write the values out or use "
                                            "fewer aliases", _line(node))
            if depth > MAX_NESTING:
                raise _raise(error, source, f"the {what} nests lists and mappings more than {MAX_NESTING} "
                                            "deep; flatten it", _line(node))
            continue
        if key in memo:
            continue
        if key in on_path:
            raise _raise(error, source, f"an alias (*name) refers to the collection that contains it; "
                                        f"a {what} cannot be recursive", _line(node))
        if type(node) is mapping:
            seen: dict[tuple[str, str], int | None] = {}
            for k, _ in node.value:
                if type(k) is scalar and k.tag != _MERGE_TAG:
                    ident = (k.tag, k.value)
                    if ident in seen:
                        first = seen[ident]
                        raise _raise(error, source, f"key {k.value!r} appears twice in one mapping"
                                                    + (f" (first at line {first})" if first else "")
                                                    + "; YAML would silently keep the last, so remove one",
                                     _line(k))
                    seen[ident] = _line(k)
        on_path.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in kids if type(c) is not scalar and id(c) not in memo)


@contextmanager
def _collector_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector while a parser builds a large object graph: the
    collections it would trigger find no garbage and made a 5 MB world load 6x slower."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def load_yaml(text: str, source: str = "<string>", *, error: type[Exception] = InputFileError,
              what: str = "YAML") -> Any:
    """Parse one YAML document safely (see the module docstring); ``None`` for an empty one."""
    loader = YAMLLoader(text)
    try:
        with _collector_paused():
            return _load_yaml(loader, source, error, what)
    finally:
        loader.dispose()


def _load_yaml(loader: Any, source: str, error: type[Exception], what: str) -> Any:
    """Compose, check (:func:`check_yaml_node`), then construct one document."""
    try:
        node = loader.get_single_node()
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        problem = getattr(e, "problem", None) or str(e)
        if getattr(e, "context", None):
            problem = f"{problem} ({e.context})"
        raise _raise(error, source, f"not valid YAML: {problem}",
                     None if mark is None else mark.line + 1) from None
    except RecursionError:     # the pure-Python composer on very deep nesting
        raise _raise(error, source, f"the {what} nests more than {MAX_NESTING} deep; flatten it") from None
    if node is None:
        return None
    check_yaml_node(node, source, error, what)
    try:
        return loader.construct_document(node)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        raise _raise(error, source, f"not valid YAML: {getattr(e, 'problem', None) or e}",
                     None if mark is None else mark.line + 1) from None


def load_yaml_file(path: str | os.PathLike[str], *, what: str = "YAML", error: type[Exception] = InputFileError) -> Any:
    """:func:`read_text` then :func:`load_yaml`, errors naming ``path``."""
    return load_yaml(read_text(path, what=what, error=error), str(path), error=error, what=f"{what} file")


# --- JSON -------------------------------------------------------------------------------
class _DuplicateKey(ValueError):
    def __init__(self, key: str):
        super().__init__(key)
        self.key = key


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise _DuplicateKey(k)
        out[k] = v
    return out


def nesting_depth(value: Any) -> int:
    """How deep lists and mappings nest in ``value`` (a scalar: 0), computed without recursion."""
    best = 0
    stack: list[tuple[Any, int]] = [(value, 1)]
    while stack:
        v, d = stack.pop()
        items: Iterable[Any]
        if isinstance(v, dict):
            items = v.values()
        elif isinstance(v, (list, tuple)):
            items = v
        else:
            continue
        best = max(best, d)
        if d > MAX_NESTING:
            return d
        stack.extend((c, d + 1) for c in items if isinstance(c, (dict, list, tuple)))
    return best


def load_json(text: str, source: str = "<string>", *, error: type[Exception] = InputFileError,
              line: int | None = None, what: str = "JSON") -> Any:
    """Parse JSON, refusing duplicate keys and nesting deeper than :data:`MAX_NESTING`.

    ``line`` is the line of a JSON Lines file the text came from (for the message).
    """
    try:
        with _collector_paused():
            value = json.loads(text, object_pairs_hook=_no_duplicates)
    except _DuplicateKey as e:
        raise _raise(error, source, f"key {e.key!r} appears twice in one JSON object; remove one", line) from None
    except RecursionError:
        raise _raise(error, source, f"the {what} nests more than {MAX_NESTING} deep", line) from None
    except json.JSONDecodeError as e:
        at = line if line is not None else e.lineno
        raise _raise(error, source, f"not valid JSON: {e.msg} at column {e.colno}", at) from None
    if nesting_depth(value) > MAX_NESTING:
        raise _raise(error, source, f"the {what} nests lists and objects more than {MAX_NESTING} deep", line)
    return value


def load_json_file(path: str | os.PathLike[str], *, what: str = "JSON", error: type[Exception] = InputFileError,
                   limit: int | None = None) -> Any:
    """:func:`read_text` then :func:`load_json`, errors naming ``path``."""
    return load_json(read_text(path, what=what, error=error, limit=limit), str(path), error=error,
                     what=f"{what} file")


def load_model_json(path: str | os.PathLike[str], *, what: str, missing: str, damaged: str, fix: str) -> Any:
    """The JSON document of a saved model (a grounder's ``model.json``, a parser's ``parser.json``),
    every failure a :class:`~dcg.errors.ModelError`: the message ``missing`` when there is no such
    file, else "PATH: DAMAGED: DETAIL; FIX" (``fix`` says what to do)."""
    p = Path(path)
    if not p.is_file():
        raise ModelError(missing)
    try:
        return load_json_file(p, what=what)
    except InputFileError as e:
        raise ModelError(f"{p}: {damaged}: {e.detail}; {fix}") from None


# --- numpy archives ---------------------------------------------------------------------
def load_npz(path: str | os.PathLike[str], *, what: str = "array", error: type[Exception] = InputFileError
             ) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` file, each header checked against the bytes really there first.

    A truncated or damaged archive, a member that is not a plain ``.npy``
    array, an object (pickle) array, or a header whose shape needs more bytes
    than the member holds is refused before any array is allocated.
    """
    p = Path(path)
    damaged = f"damaged {what} file"
    fix = "; retrain the model or copy the model directory again"
    if not p.is_file():
        raise _raise(error, p, f"{what} file not found{fix}")
    try:
        with zipfile.ZipFile(p) as zf:
            for info in zf.infolist():
                if not info.filename.endswith(".npy"):
                    raise _raise(error, p, f"{damaged}: member {info.filename!r} is not a .npy array{fix}")
                with zf.open(info) as fh:
                    version = np.lib.format.read_magic(fh)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
                    elif version == (2, 0):
                        shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
                    else:
                        raise ValueError(f"unsupported .npy format version {version}")
                    header = fh.tell()
                if dtype.hasobject:
                    raise _raise(error, p, f"{damaged}: {info.filename} holds Python objects, which "
                                           f"are never loaded (no pickles){fix}")
                need = math.prod(int(s) for s in shape) * dtype.itemsize
                have = info.file_size - header
                if need != have:
                    raise _raise(error, p, f"{damaged}: {info.filename} claims shape {tuple(shape)} "
                                           f"({need:,} bytes) but holds {have:,} bytes{fix}")
            with np.load(p, allow_pickle=False) as z:
                return {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, zlib.error, EOFError, ValueError, OSError) as e:
        if isinstance(e, DCGError):
            raise
        raise _raise(error, p, f"{damaged} ({type(e).__name__}: {e}){fix}") from None


# --- output paths -----------------------------------------------------------------------
def _check_parent(p: Path, what: str) -> None:
    try:
        name_max = os.pathconf(p.parent if p.parent.exists() else "/", "PC_NAME_MAX")
    except (OSError, ValueError):
        name_max = 255
    for part in p.parts:
        if len(os.fsencode(part)) > name_max:
            raise OutputPathError(f"{p}: {what}: the name {part[:40]!r}... is longer than "
                                  f"{name_max} bytes; choose a shorter one")
    ancestor = p.parent
    while True:
        try:
            st = ancestor.stat()
            break
        except FileNotFoundError:
            if ancestor == ancestor.parent:
                raise OutputPathError(f"{p}: {what}: no existing folder on its path") from None
            ancestor = ancestor.parent
        except NotADirectoryError:
            ancestor = ancestor.parent      # climb to the file that blocks the path
        except OSError as e:
            raise OutputPathError(f"{p}: {what}: cannot use this path: {e.strerror or e}") from None
    if not stat.S_ISDIR(st.st_mode):
        raise OutputPathError(f"{p}: {what}: {ancestor} is a file, not a folder, so nothing can be "
                              "written under it; choose another path")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputPathError(f"{p}: {what}: no permission to write in {ancestor}; choose another path")


def _stat_or_none(p: Path, what: str) -> os.stat_result | None:
    """``p``'s status, None if nothing is there yet; any other failure is a clear error."""
    try:
        return p.stat()
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as e:
        raise OutputPathError(f"{p}: {what}: cannot use this path: {e.strerror or e}") from None


def check_output_file(path: str | os.PathLike[str], what: str = "output file") -> Path:
    """Refuse, before any work, an output file path that cannot be written; returns it as a Path."""
    if not str(path).strip():
        raise OutputPathError(f"{what}: the path is empty; give a file name")
    p = Path(path)
    st = _stat_or_none(p, what)
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputPathError(f"{p}: {what}: is a directory; give a file name (e.g. {p / 'out'})")
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise OutputPathError(f"{p}: {what}: is not a regular file (a device or pipe); give a file name")
    _check_parent(p, what)
    return p


def check_output_dir(path: str | os.PathLike[str], what: str = "output directory") -> Path:
    """Refuse, before any work, an output directory path that cannot be created or written."""
    if not str(path).strip():
        raise OutputPathError(f"{what}: the path is empty; give a directory")
    p = Path(path)
    st = _stat_or_none(p, what)
    if st is not None:
        if not stat.S_ISDIR(st.st_mode):
            raise OutputPathError(f"{p}: {what}: is a file, not a directory; give a directory path")
        if not os.access(p, os.W_OK | os.X_OK):
            raise OutputPathError(f"{p}: {what}: no permission to write in it; choose another directory")
    _check_parent(p, what)
    return p
