"""Fitting a Grounder from a training config."""

from __future__ import annotations

import hashlib
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from dcg.corpus import Corpus, Example, load_corpus
from dcg.errors import DCGError
from dcg.model import make_model
from dcg.space import SymbolSpace
from dcg.world import World
from features.featurizer import Featurizer

from .config import resolve_path
from .dataset import build_training_rows
from .grounder import Grounder


@dataclass(frozen=True)
class TrainReport:
    """What training did and how long it took (logged to mlflow as metrics)."""

    n_examples: int
    n_phrases: int
    n_rows: int
    n_unique_rows: int
    n_features: int
    n_positive_rows: int
    featurize_s: float
    fit_s: float
    parser_s: float
    train_s: float
    optimizer_iterations: int
    converged: bool
    corpus_hash: str
    parser: bool

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def select_examples(corpus: Corpus, splits: Sequence[str], corpus_cfg: Mapping[str, Any],
                    seed: int, fraction: float = 1.0) -> list[Example]:
    """Examples of ``splits`` after the tag filters and a seeded ``fraction`` subsample (order kept)."""
    examples = corpus.split(*splits)
    tags = set(corpus_cfg.get("tags") or ())
    exclude = set(corpus_cfg.get("exclude_tags") or ())
    if tags:
        examples = [e for e in examples if tags & set(e.tags)]
    if exclude:
        examples = [e for e in examples if not exclude & set(e.tags)]
    if fraction < 1.0 and examples:
        k = max(1, math.ceil(fraction * len(examples)))
        keep = np.sort(np.random.default_rng(seed).permutation(len(examples))[:k])
        examples = [examples[i] for i in keep]
    return examples


def corpus_hash(examples: Sequence[Example]) -> str:
    """sha256 of the examples as trained on (ids, utterances, trees, the worlds' content)."""
    h = hashlib.sha256()
    for e in examples:
        h.update(json.dumps({"id": e.id, "utterance": e.utterance, "tree": e.tree.to_string(),
                             "world": e.world.to_dict()}, sort_keys=True).encode("utf-8"))
        h.update(b"\n")
    return h.hexdigest()


def _fit_parser(trees: list) -> tuple[Any, float]:
    """A parser fitted on the training trees, when dcg.parse exists in this checkout."""
    try:
        from dcg.parse import UtteranceParser
    except ImportError:
        return None, 0.0
    t0 = time.perf_counter()
    parser = UtteranceParser().fit(trees)
    return parser, time.perf_counter() - t0


def train_grounder(cfg: Mapping[str, Any], corpus: Corpus | None = None,
                   examples: Sequence[Example] | None = None,
                   log: Callable[[str], None] = lambda s: None,
                   fit_parser: bool = True) -> tuple[Grounder, TrainReport]:
    """Train a Grounder as the config says; ``examples`` overrides the config's corpus selection."""
    t_start = time.perf_counter()
    seed = int(cfg["seed"])
    if examples is None:
        if corpus is None:
            corpus = load_corpus(resolve_path(cfg["corpus"]["path"]))
        examples = select_examples(corpus, cfg["corpus"]["train_splits"], cfg["corpus"], seed,
                                   cfg["corpus"]["train_fraction"])
    examples = list(examples)
    if not examples:
        raise DCGError("no training examples selected: check corpus.path, corpus.train_splits and the tag filters")
    space_of = corpus.space if corpus is not None else _space_cache()
    featurizer = Featurizer(cfg["features"]["groups"])
    t0 = time.perf_counter()
    rows = build_training_rows(featurizer, examples, space_of)
    featurizer.freeze_with(rows.feature_keys)
    featurize_s = time.perf_counter() - t0
    log(f"featurised {rows.n_examples} examples, {rows.n_phrases} phrases: {rows.n_rows} rows "
        f"({rows.n_unique_rows} distinct), {rows.n_features} features in {featurize_s:.2f}s")
    model = make_model(cfg["model"]["kind"], cfg["model"], seed)
    t0 = time.perf_counter()
    fit_kw: dict[str, Any] = {}
    dev_split = cfg["corpus"].get("dev_split")
    if dev_split and getattr(model, "uses_validation", False):
        if corpus is None or dev_split not in corpus.splits:
            raise DCGError(f"corpus.dev_split: no split {dev_split!r} in the corpus to stop early on")
        dev = select_examples(corpus, [dev_split], cfg["corpus"], seed)
        if dev:
            from .neural import validation_rows

            fit_kw["validation"] = validation_rows(featurizer, dev, space_of)
            log(f"early stopping on {len(dev)} {dev_split} examples")
    # a model that fits on products (the log-linear one) gets the factored rows, others the matrix
    design = rows.rows if getattr(model, "fits_linear_rows", False) and rows.rows.factored else rows.X
    model.fit(design, rows.y, sample_weight=rows.weight, **fit_kw)
    fit_s = time.perf_counter() - t0
    log(f"fitted the {model.kind} factor model in {fit_s:.2f}s")
    parser, parser_s = _fit_parser([e.tree for e in examples]) if fit_parser else (None, 0.0)
    digest = corpus_hash(examples)
    report = TrainReport(
        n_examples=rows.n_examples, n_phrases=rows.n_phrases, n_rows=rows.n_rows,
        n_unique_rows=rows.n_unique_rows, n_features=rows.n_features,
        n_positive_rows=int(rows.weight[rows.y].sum()), featurize_s=featurize_s, fit_s=fit_s,
        parser_s=parser_s, train_s=time.perf_counter() - t_start,
        optimizer_iterations=int(getattr(model, "n_iter_", 0)),
        converged=bool(getattr(model, "converged_", True)), corpus_hash=digest, parser=parser is not None)
    nonempty = cfg["inference"].get("nonempty", "never")
    if nonempty == "auto":
        nonempty = "always" if all(p.groundings for e in examples for p in e.tree.postorder()) else "never"
    space_builder = corpus.symbol_space if corpus is not None else "astrobee"
    parsing = cfg["inference"].get("parser", "auto")
    if parsing == "auto":
        parsing = "chunk" if space_builder == "astrobee" else "pcfg"
    grounder = Grounder(featurizer, model, parser=parser, parsing=parsing,
                        min_confidence=float(cfg["inference"].get("min_confidence", 0.0)),
                        min_task_confidence=float(cfg["inference"].get("min_task_confidence", 0.0)),
                        beam_width=cfg["inference"]["beam_width"],
                        max_contexts=cfg["inference"]["max_contexts"],
                        prune_margin=cfg["inference"]["prune_margin"], nonempty=nonempty == "always",
                        space_builder=space_builder, config=cfg,
                        metadata={"corpus_hash": digest, "training": report.as_dict(),
                                  "example_ids_head": [e.id for e in examples[:20]]})
    if corpus is not None:
        # Ground the training worlds in the spaces the corpus built (shared feature tables).
        for e in examples:
            grounder.use_space(e.world, corpus.space(e.world))
    return grounder, report


def _space_cache() -> Callable[[World], SymbolSpace]:
    from dcg.space import build_symbol_space

    spaces: dict[int, tuple[World, SymbolSpace]] = {}

    def space_of(world: World) -> SymbolSpace:
        hit = spaces.get(id(world))
        if hit is None or hit[0] is not world:
            hit = spaces[id(world)] = (world, build_symbol_space(world))
        return hit[1]

    return space_of


def root_correct(gold, grounding) -> bool:
    return tuple(gold.groundings or ()) == tuple(grounding.root)


def training_accuracy(grounder: Grounder, examples: Sequence[Example], limit: int, seed: int) -> tuple[float, int]:
    """Root accuracy on (a seeded sample of at most ``limit``) training examples."""
    examples = list(examples)
    if len(examples) > limit:
        idx = np.sort(np.random.default_rng(seed).permutation(len(examples))[:limit])
        examples = [examples[i] for i in idx]
    if not examples:
        return float("nan"), 0
    hits = sum(root_correct(e.tree, grounder.ground_tree(e.tree, e.world, e.utterance)) for e in examples)
    return hits / len(examples), len(examples)
