"""The Grounder: utterance (or phrase tree) + world -> grounded meaning.

This is the API the rest of the system uses (state controller, chat,
scenarios, annotation, sweeps)::

    g = Grounder.load("runs/models/default")
    result = g.ground("go to the harmony capsule", world)
    result.kind, result.root      # 'action', (Symbol<action(navigate,harmony)>,)

A model directory holds ``model.json`` (format and version, the training
config, the training corpus hash, feature vocabulary, checksums of the other
files), ``features.npz`` (the feature keys), the factor model's files
(``factor.json``, for the log-linear model ``weights.npz`` and
``loglinear.json``) and, when a parser was trained, ``parser/``. No pickles.
Saving is atomic: the directory is written under a temporary name and renamed.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dcg import __version__
from dcg.chunker import CHUNKER_VERSION, chunk_parse
from dcg.corpus import SPACE_BUILDERS
from dcg.coverage import lone_visit_command, uncovered
from dcg.errors import DCGError, ModelError
from dcg.inference import Context, beam_search
from dcg.kinds import Kind, canonical_root, classify_root
from dcg.model import FactorModel, load_model, save_model
from dcg.readers import load_model_json, load_npz
from dcg.space import SymbolSpace
from dcg.symbols import Symbol
from dcg.tasks import Task, task_of
from dcg.text import tokenize
from dcg.tree import Phrase, Word
from dcg.world import World, atomic_directory
from features.featurizer import Featurizer

FORMAT = "dcg-grounder"
FORMAT_VERSION = 1
MODEL_FILE = "model.json"
#: how the reason of a reading held back for want of confidence begins (the controller says such a
#: reading back: "I think you mean ...")
NOT_SURE_REASON = "not sure enough to act"


def _unknown_words(tokens: Sequence[str]) -> str:
    """The reason of an utterance none of whose words the model has seen (the controller names the
    words back from it: pipeline.control.state_controller)."""
    return "none of the words (" + " ".join(tokens) + ") was seen in training"
FEATURES_FILE = "features.npz"
PARSER_DIR = "parser"

UNKNOWN = Kind.UNKNOWN
#: How raw text becomes a phrase tree (``Grounder.parsing``).
PARSINGS = ("chunk", "pcfg")


@dataclass(frozen=True)
class PhraseGrounding:
    """One phrase's predicted grounding set, with p(true) of each symbol."""

    label: str
    words: tuple[str, ...]            # the phrase's span (all its tokens)
    symbols: tuple[Symbol, ...]
    probabilities: tuple[float, ...]


@dataclass(frozen=True)
class Grounding:
    """The result of grounding one utterance."""

    utterance: str
    tree: Phrase                      # annotated with the predicted sets
    root: tuple[Symbol, ...]
    kind: Kind                        # dcg.kinds.Kind: what the robot does with it
    phrases: tuple[PhraseGrounding, ...]   # post-order, root last
    reason: str | None
    latency_ms: float
    score: float                      # joint log-probability of the chosen solution
    #: p(true) of the least certain root symbol (1.0 for an empty root): how sure the factor
    #: model is of what the robot would act on
    confidence: float = 1.0
    #: what a grounding below the grounder's ``min_confidence`` would have been ("did you mean")
    suggestion: tuple[Symbol, ...] = ()
    #: the multi-step task the root expresses (kind ``task``; :func:`dcg.tasks.task_of`), else None
    task: Task | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "utterance": self.utterance, "kind": self.kind.value,
            "symbols": [s.text for s in self.root], "reason": self.reason,
            "latency_ms": round(self.latency_ms, 4), "score": self.score,
            "confidence": round(self.confidence, 6), "suggestion": [s.text for s in self.suggestion],
            "task": None if self.task is None else self.task.describe(),
            "tree": self.tree.to_string(),
            "phrases": [{"label": p.label, "words": list(p.words), "symbols": [s.text for s in p.symbols],
                         "probabilities": [round(x, 6) for x in p.probabilities]} for p in self.phrases],
        }


def _flat_tree(tokens: Sequence[str]) -> Phrase:
    return Phrase("FRAG", tuple(Word("UNK", t) for t in tokens), ())


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _files(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file() and p.name != MODEL_FILE)


class Grounder:
    """A trained DCG: featurizer + factor model + beam search (+ an optional parser).

    Parameters are the fitted parts; build one with :func:`train.fit.train_grounder`
    or :meth:`load`. ``beam_width`` and ``max_contexts`` may be changed on a
    loaded grounder (``g.beam_width = 1`` is greedy); ``prune_margin`` (nats) drops
    kept solutions that far below a phrase's best (``float('inf')``: exact beam).
    """

    def __init__(self, featurizer: Featurizer, model: FactorModel, *, parser: Any = None,
                 parsing: str = "pcfg", beam_width: int = 4, min_confidence: float = 0.0, max_contexts: int = 16,
                 min_task_confidence: float = 0.0,
                 prune_margin: float = 5.0,
                 nonempty: bool = False, space_builder: str = "astrobee",
                 config: Mapping[str, Any] | None = None, metadata: Mapping[str, Any] | None = None,
                 space_cache_size: int = 32):
        if not featurizer.fitted:
            raise ModelError("the featurizer is not fitted")
        if model.n_features != featurizer.n_features:
            raise ModelError(f"factor model has {model.n_features} features, the featurizer "
                             f"{featurizer.n_features}: they were not trained together")
        if space_builder not in SPACE_BUILDERS:
            raise ModelError(f"unknown symbol space builder {space_builder!r}; known: {sorted(SPACE_BUILDERS)}")
        if parsing not in PARSINGS:
            raise ModelError(f"unknown parsing {parsing!r}; known: {', '.join(PARSINGS)}")
        if not 0.0 <= min_confidence < 1.0:
            raise ValueError(f"min_confidence must be in [0, 1), got {min_confidence}")
        if beam_width < 1 or max_contexts < 1 or not prune_margin > 0:
            raise ValueError("beam_width and max_contexts must be at least 1, prune_margin positive")
        self.featurizer = featurizer
        self.model = model
        self.parser = parser
        #: how :meth:`ground` turns raw text into a tree: "chunk" (dcg.chunker, with the
        #: world's names and geometry) or "pcfg" (the trained :attr:`parser`)
        self.parsing = parsing
        #: below this confidence a command or fact is not acted on: kind unknown, with the
        #: grounding kept as ``suggestion`` ("did you mean ...?")
        self.min_confidence = float(min_confidence)
        if not 0.0 <= min_task_confidence < 1.0:
            raise ValueError(f"min_task_confidence must be in [0, 1), got {min_task_confidence}")
        #: a multi-step task acts on more at once than a single command: it may ask for more certainty
        self.min_task_confidence = float(min_task_confidence)
        self.beam_width = beam_width
        self.max_contexts = max_contexts
        self.prune_margin = float(prune_margin)
        #: never predict an empty grounding set (``inference.nonempty``; auto: the training
        #: corpus had none)
        self.nonempty = bool(nonempty)
        #: score linear models from factored features (same numbers, no matrices); False
        #: forces the generic path through the feature matrix, as a neural model takes it.
        self.fast_linear = True
        self.space_builder = space_builder
        self.config = dict(config or {})
        self.metadata = dict(metadata or {})
        self._spaces: OrderedDict[int, tuple[World, SymbolSpace]] = OrderedDict()
        self._space_cache_size = space_cache_size

    # --- spaces ----------------------------------------------------------------------
    @property
    def space_cache_size(self) -> int:
        """How many worlds' symbol spaces (with their feature tables) are kept."""
        return self._space_cache_size

    @space_cache_size.setter
    def space_cache_size(self, size: int) -> None:
        if size < 1:
            raise ValueError(f"space_cache_size must be at least 1, got {size}")
        self._space_cache_size = int(size)
        while len(self._spaces) > self._space_cache_size:
            self._spaces.popitem(last=False)

    def space(self, world: World) -> SymbolSpace:
        """The world's symbol space, cached (with its feature tables) for the last few worlds."""
        hit = self._spaces.get(id(world))
        if hit is not None and hit[0] is world:
            self._spaces.move_to_end(id(world))
            return hit[1]
        space = SPACE_BUILDERS[self.space_builder](world)
        self._spaces[id(world)] = (world, space)
        while len(self._spaces) > self._space_cache_size:
            self._spaces.popitem(last=False)
        return space

    def use_space(self, world: World, space: SymbolSpace) -> None:
        """Ground in ``world`` with a given space (e.g. a corpus's extended space)."""
        self._spaces[id(world)] = (world, space)

    # --- grounding ---------------------------------------------------------------------
    def known_words(self, tokens: Sequence[str]) -> list[str]:
        return [t for t in tokens if t.lower() in self.featurizer.known_words]

    def ground_tree(self, tree: Phrase, world: World, utterance: str | None = None,
                    *, _started: float | None = None) -> Grounding:
        """Ground every phrase of ``tree`` (its annotations, if any, are ignored)."""
        start = time.perf_counter() if _started is None else _started
        tokens = tree.tokens()
        utterance = " ".join(tokens) if utterance is None else utterance
        if not self.known_words(tokens):
            why = "empty utterance" if not tokens else _unknown_words(tokens)
            return self._unknown(utterance, tree.strip() if len(tree) else tree, why, start)
        space = self.space(world)
        n = len(space)
        featurizer, model = self.featurizer, self.model

        # hasattr, not isinstance: runtime Protocol checks cost tens of microseconds each.
        linear = self.fast_linear and hasattr(model, "linear_weights")
        fast = hasattr(model, "log_proba_rows")

        def scorer(i: int, phrase: Phrase, contexts: Sequence[Context]) -> np.ndarray:
            if linear:
                coef, intercept = model.linear_weights()  # type: ignore[attr-defined]
                return featurizer.linear_logits(phrase, space, contexts, coef, intercept)
            base = featurizer.phrase_base(phrase, space)
            if fast:
                rows, cols, n_rows = featurizer.phrase_rows(phrase, space, contexts, base)
                logp = model.log_proba_rows(rows, cols, n_rows)  # type: ignore[attr-defined]
            else:
                logp = model.log_proba(featurizer.phrase_matrix(phrase, space, contexts, base))
            return logp.reshape(len(contexts), n, 2)

        result = beam_search(tree, scorer, self.beam_width, self.max_contexts, self.prune_margin,
                             nonempty=self.nonempty)
        symbols = space.symbols
        sets = {i: tuple(symbols[r] for r in sol.rows) for i, sol in enumerate(result.solutions)}
        annotated = tree.with_groundings(sets)
        phrases = tuple(
            PhraseGrounding(p.label, tuple(p.tokens()), sets[i], sol.probabilities)
            for i, (p, sol) in enumerate(zip(result.phrases, result.solutions)))
        root = canonical_root(sets[len(phrases) - 1])
        trip = lone_visit_command(tokens, world, root)     # "head over to columbus": visit(columbus) alone
        root = (trip,) if trip is not None else root
        kind, reason = classify_root(root, world)
        confidence = min(result.solutions[-1].probabilities, default=1.0)
        suggestion: tuple[Symbol, ...] = ()
        needed = max(self.min_confidence, self.min_task_confidence) if kind == Kind.TASK else self.min_confidence
        if kind.acts and confidence < needed:
            suggestion, kind = root, Kind.UNKNOWN
            reason = f"{NOT_SURE_REASON} (confidence {confidence:.2f})"
        task = task_of(root, world) if kind == Kind.TASK else None
        if kind.acts and not suggestion:   # never act on a reading that leaves out part of what was said
            gap = uncovered(tokens, world, root, kind, task)
            if gap is not None:
                suggestion, kind, task, reason = root, Kind.UNKNOWN, None, gap
        return Grounding(utterance=utterance, tree=annotated, root=root if not suggestion else (),
                         kind=kind, phrases=phrases, reason=reason,
                         latency_ms=(time.perf_counter() - start) * 1e3, score=float(result.score),
                         confidence=float(confidence), suggestion=suggestion, task=task)

    def ground(self, utterance: str, world: World) -> Grounding:
        """Parse raw text with :attr:`parser` and ground it.

        Never raises for bad text: an empty utterance, one with no known word,
        or one the parser cannot cover gets kind ``unknown`` and a reason. A
        model without a parser raises :class:`DCGError` (pass a tree instead).
        """
        start = time.perf_counter()
        tokens = tokenize(utterance or "")
        if not tokens:
            return self._unknown(utterance or "", _flat_tree(()), "empty utterance", start)
        if not self.known_words(tokens):
            return self._unknown(utterance, _flat_tree(tokens), _unknown_words(tokens), start)
        if self.parsing == "pcfg" and self.parser is None:
            raise DCGError("this model has no parser; pass a tree (dcg ground --tree '(VP ...)')")
        try:
            tree = chunk_parse(utterance, world) if self.parsing == "chunk" else self.parser.parse(utterance)
        except DCGError as e:
            return self._unknown(utterance, _flat_tree(tokens), f"cannot parse the utterance: {e}", start)
        return self.ground_tree(tree, world, utterance, _started=start)

    def _unknown(self, utterance: str, tree: Phrase, reason: str, start: float) -> Grounding:
        annotated = tree.with_groundings({}) if tree.children else tree
        return Grounding(utterance=utterance, tree=annotated, root=(), kind=UNKNOWN,
                         phrases=tuple(PhraseGrounding(p.label, tuple(p.tokens()), (), ())
                                       for p in annotated.postorder()) if tree.children else (),
                         reason=reason, latency_ms=(time.perf_counter() - start) * 1e3, score=0.0)

    # --- persistence -----------------------------------------------------------------
    def save(self, model_dir: str | os.PathLike[str]) -> None:
        """Write the model directory atomically (a temp dir renamed into place)."""
        target = Path(model_dir)
        if target.exists() and not target.is_dir():
            raise ModelError(f"{target}: exists and is not a directory")
        if target.is_dir() and any(target.iterdir()) and not (target / MODEL_FILE).is_file():
            raise ModelError(f"{target}: refusing to overwrite a non-empty directory that is not a model")
        with atomic_directory(target) as tmp:
            meta, arrays = self.featurizer.to_state()
            np.savez(tmp / FEATURES_FILE, allow_pickle=True, **arrays)   # the default; explicit for mypy
            save_model(self.model, tmp)
            if self.parser is not None:
                self.parser.save(tmp / PARSER_DIR)
            doc = {
                "format": FORMAT, "format_version": FORMAT_VERSION, "dcg_version": __version__,
                "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "factor_kind": self.model.kind, "n_features": self.featurizer.n_features,
                "space_builder": self.space_builder,
                "inference": {"parsing": self.parsing, "chunker_version": CHUNKER_VERSION,
                              "min_confidence": self.min_confidence,
                              "min_task_confidence": self.min_task_confidence,
                              "beam_width": self.beam_width, "max_contexts": self.max_contexts,
                              "prune_margin": self.prune_margin, "nonempty": self.nonempty},
                "parser": self.parser is not None,
                "config": self.config, "metadata": self.metadata, "features": meta,
                "checksums": {f: _sha256(tmp / f) for f in _files(tmp)},
            }
            (tmp / MODEL_FILE).write_text(json.dumps(doc, indent=1, default=str), encoding="utf-8")

    @classmethod
    def load(cls, model_dir: str | os.PathLike[str]) -> Grounder:
        """Load a model directory; a missing, damaged or incompatible one raises :class:`ModelError`."""
        d = Path(model_dir)
        path = d / MODEL_FILE
        doc = load_model_json(path, what="model", missing=f"{d}: no model here ({MODEL_FILE} not found); train one "
                              "with `dcg train`", damaged="damaged model file", fix="retrain it (dcg train)")
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            fmt = doc.get("format") if isinstance(doc, dict) else None
            raise ModelError(f"{path}: not a DCG grounder model (format {fmt!r})")
        if doc.get("format_version") != FORMAT_VERSION:
            raise ModelError(f"{path}: model format version {doc.get('format_version')!r} is not supported "
                             f"(this dcg reads version {FORMAT_VERSION}); retrain the model")
        try:
            checksums = dict(doc["checksums"])
            for name, digest in checksums.items():
                f = d / name
                if not f.is_file():
                    raise ModelError(f"{d}: damaged model: file {name} is missing")
                if _sha256(f) != digest:
                    raise ModelError(f"{d}: damaged model: {name} does not match its checksum")
            arrays = load_npz(d / FEATURES_FILE, what="feature tables", error=ModelError)
            featurizer = Featurizer.from_state(doc["features"], arrays)
            model = load_model(d)
            parser = None
            if doc.get("parser") and (d / PARSER_DIR).is_dir():
                parser = _load_parser(d / PARSER_DIR)
            inference = doc.get("inference", {})
            if inference.get("parsing") == "chunk" and inference.get("chunker_version") != CHUNKER_VERSION:
                raise ModelError(f"{d}: trained on the trees of chunker version "
                                 f"{inference.get('chunker_version')!r}, this dcg brackets with version "
                                 f"{CHUNKER_VERSION}; retrain the model (dcg train)")
            return cls(featurizer, model, parser=parser, parsing=str(inference.get("parsing", "pcfg")),
                       min_confidence=float(inference.get("min_confidence", 0.0)),
                       min_task_confidence=float(inference.get("min_task_confidence", 0.0)),
                       beam_width=int(inference.get("beam_width", 4)),
                       max_contexts=int(inference.get("max_contexts", 16)),
                       prune_margin=float(inference.get("prune_margin", 5.0)),
                       nonempty=bool(inference.get("nonempty", False)),
                       space_builder=doc.get("space_builder", "astrobee"),
                       config=doc.get("config"), metadata=doc.get("metadata"))
        except ModelError:
            raise
        except (KeyError, TypeError, ValueError, OSError, AttributeError, IndexError) as e:
            raise ModelError(f"{d}: damaged or incompatible model: {type(e).__name__}: {e}; "
                             "retrain it (dcg train)") from None


def _load_parser(path: Path) -> Any:
    try:
        from dcg.parse import UtteranceParser
    except ImportError:
        return None  # the model still grounds trees; ground() then says there is no parser
    try:
        return UtteranceParser.load(path)
    except DCGError as e:
        raise ModelError(f"{path}: cannot load the model's parser: {e}") from None
