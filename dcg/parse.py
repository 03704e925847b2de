"""Constituency parsing of raw utterances with a PCFG induced from the corpus trees.

The model is an :class:`nltk.PCFG` induced (:func:`nltk.induce_pcfg`) from the
training trees after binarisation with :meth:`nltk.Tree.chomsky_normal_form`
(right factored, horizontal Markov order ``horz``, parent annotation order
``vert``); unary rules (``NP -> NNS``, ``NP -> NP``) are kept, not collapsed. A
synthetic start symbol ``TOP -> <root label>`` learns which labels head a
sentence. Defaults (``horz=1, vert=2``) were chosen by 5-fold bracket F1 on the
h2sl corpora and the Astrobee corpus. When the main grammar has no parse, a
coarser back-off grammar (``horz=0, vert=0``, induced from the same trees) is
tried. Parsing is our own exact Viterbi CKY over those grammars (binary rules,
a precomputed max-product unary closure, lexical rules): it finds a best tree of
the same probability as :class:`nltk.ViterbiParser` (ties aside) 30-120 times
faster (0.05-0.35 ms against 2-43 ms for 5-13 words); trees are de-binarised as
:meth:`nltk.Tree.un_chomsky_normal_form` does. An LRU cache maps token tuples to
trees (parse trees are immutable; a hit costs about 2 us).

Words. Utterances are tokenised with :func:`dcg.text.tokenize` (lower case,
sentence punctuation dropped) and *every token stays a leaf*: the corpus keeps
politeness ("please") and address ("astrobee") as words, and the grounder and
corpus validation need leaves equal to the tokens. Normalisation therefore only
changes how a token is *looked up*, never the leaf:

* a known word uses its relative-frequency emission ``P(word | tag)``;
* an unseen number ("2" when only "two" was seen, or the reverse) uses the pooled
  emission of the cardinals seen in training;
* any other unseen word gets tags from a learnt unknown-word model: a
  multinomial naive Bayes over suffix, shape and context features (previous and
  next token) in which every word *type* weighs one (so open classes dominate);
  its ``P(tag | features) / P(tag)`` is the emission (Bayes inversion);
* if the grammar has no parse for the whole utterance, politeness/address words
  (``please``, ``astrobee``, ``hey``...) are set aside, the rest is parsed and
  they are re-attached as words of the root phrase; if there is still no parse,
  the fallback tree is the root label (most frequent) over the fewest
  best-scoring chart fragments that cover the utterance (phrases the grammar did
  find, and tagged words). A parse never raises for non-empty input; an empty
  utterance is a :class:`dcg.errors.DCGError`.

The saved model (``save(dir)``) is pure JSON (``parser.json``: each PCFG's
productions and probabilities, the lexicon counts and the unknown-word model;
``grammar.pcfg`` is a readable copy). Loading compiles the tables straight from
the JSON without importing nltk (about 2 s to import); :attr:`grammars` builds
the :class:`nltk.PCFG` objects on first use.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections import Counter, OrderedDict, defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import DCGError, ModelError
from .text import tokenize
from .tree import Node, Phrase, Word

FORMAT = "dcg-pcfg-parser"
VERSION = 1
START = "TOP"
NEG_INF = float("-inf")
#: Longer utterances get a flat tree (CKY is cubic in the length).
MAX_TOKENS = 60

#: Words of politeness and address that a grammar may not cover; they are kept
#: as leaves but can be set aside while parsing the rest (see the module doc).
FILLER_WORDS = {
    "please": "UH", "kindly": "RB", "thanks": "UH", "thank": "VB", "you": "PRP",
    "hey": "UH", "hi": "UH", "hello": "UH", "ok": "UH", "okay": "UH", "now": "RB",
    "astrobee": "NNP", "robot": "NN", "bumble": "NNP", "honey": "NNP", "queen": "NNP",
}
_CARDINALS = {
    "zero", "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
    "eleven", "twelve", "thirteen", "fourteen", "fifteen", "sixteen", "seventeen",
    "eighteen", "nineteen", "twenty", "thirty", "forty", "fifty", "hundred",
}
_NUMBER = re.compile(r"[+-]?\d+([.,]\d+)?\Z")


def is_cardinal(token: str) -> bool:
    """A number written in digits ("2", "3.5") or a cardinal word ("two")."""
    return bool(_NUMBER.match(token)) or token in _CARDINALS


def normalize_tokens(utterance: str) -> list[str]:
    """The parser's tokens: :func:`dcg.text.tokenize` (the corpus's own tokens)."""
    return tokenize(utterance)


# --- unknown words -------------------------------------------------------------------
def word_features(tokens: Sequence[str], i: int) -> list[str]:
    """Shape, suffix and context features of token ``i`` (for the unknown-word model)."""
    w = tokens[i]
    f = [f"suf1={w[-1:]}", f"suf2={w[-2:]}", f"suf3={w[-3:]}", f"pre2={w[:2]}"]
    if is_cardinal(w):
        f.append("shape=number")
    elif any(ch.isdigit() for ch in w):
        f.append("shape=hasdigit")
    elif "-" in w:
        f.append("shape=hyphen")
    elif "'" in w:
        f.append("shape=apostrophe")
    elif "_" in w:
        f.append("shape=underscore")
    else:
        f.append("shape=alpha")
    f.append(f"len={min(len(w), 8)}")
    f.append(f"prev={tokens[i - 1] if i > 0 else '<s>'}")
    f.append(f"next={tokens[i + 1] if i + 1 < len(tokens) else '</s>'}")
    if i == 0:
        f.append("first")
    return f


@dataclass
class UnknownWordModel:
    """Multinomial naive Bayes ``P(tag | features)`` learnt from the training words."""

    prior: dict[str, float]                      # log P(tag) over word types
    feature_counts: dict[str, dict[str, float]]  # tag -> feature -> weighted count
    tag_totals: dict[str, float]                  # tag -> number of feature occurrences
    n_features: int
    alpha: float = 0.5
    min_prob: float = 0.02

    @classmethod
    def fit(cls, sentences: list[list[tuple[str, str]]], word_counts: Mapping[str, int],
            alpha: float = 0.5) -> UnknownWordModel:
        """Each word *type* weighs 1 in total (each occurrence 1/count): an unseen word is
        more like the many rare nouns than like the one frequent "there" (EX)."""
        # float weights: defaultdict(float), not Counter (whose counts are ints to the type checker)
        feats: defaultdict[str, defaultdict[str, float]] = defaultdict(lambda: defaultdict(float))
        types: defaultdict[str, float] = defaultdict(float)
        vocab: set[str] = set()
        for sent in sentences:
            toks = [w for w, _ in sent]
            for i, (w, t) in enumerate(sent):
                weight = 1.0 / word_counts[w]
                for f in word_features(toks, i):
                    feats[t][f] += weight
                    vocab.add(f)
                types[t] += weight
        tags = sorted(feats)
        total = sum(types.values())
        prior = {t: math.log(types[t] / total) for t in tags}
        return cls(prior=prior, feature_counts={t: dict(c) for t, c in feats.items()},
                   tag_totals={t: sum(c.values()) for t, c in feats.items()},
                   n_features=max(len(vocab), 1), alpha=alpha)

    def posterior(self, tokens: Sequence[str], i: int) -> dict[str, float]:
        """``P(tag | features)`` for the tags above ``min_prob`` (renormalised)."""
        fs = word_features(tokens, i)
        scores: dict[str, float] = {}
        for t, lp in self.prior.items():
            fc = self.feature_counts.get(t, {})
            denom = math.log(self.tag_totals.get(t, 0) + self.alpha * self.n_features)
            s = lp
            for f in fs:
                s += math.log(fc.get(f, 0) + self.alpha) - denom
            scores[t] = s
        m = max(scores.values())
        z = sum(math.exp(s - m) for s in scores.values())
        probs = {t: math.exp(s - m) / z for t, s in scores.items()}
        keep = {t: p for t, p in probs.items() if p >= self.min_prob} or {max(probs, key=probs.__getitem__): 1.0}
        zk = sum(keep.values())
        return {t: p / zk for t, p in keep.items()}

    def to_json(self) -> dict[str, Any]:
        return {"prior": self.prior, "feature_counts": self.feature_counts,
                "tag_totals": self.tag_totals, "n_features": self.n_features,
                "alpha": self.alpha, "min_prob": self.min_prob}

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> UnknownWordModel:
        return cls(prior=d["prior"], feature_counts=d["feature_counts"], tag_totals=d["tag_totals"],
                   n_features=d["n_features"], alpha=d["alpha"], min_prob=d["min_prob"])


# --- grammar tables ------------------------------------------------------------------
def _base_label(label: str) -> str:
    """Strip nltk's parent annotation (``NP^<VP>`` -> ``NP``)."""
    k = label.find("^")
    return label if k < 0 else label[:k]


def _pcfg_to_json(g: Any) -> dict[str, Any]:   # g: an nltk.PCFG (nltk has no type information)
    from nltk.grammar import Nonterminal

    rules, lexical = [], []
    for p in g.productions():
        rhs = p.rhs()
        if len(rhs) == 1 and not isinstance(rhs[0], Nonterminal):
            lexical.append([p.lhs().symbol(), rhs[0], p.prob()])
        else:
            rules.append([p.lhs().symbol(), [r.symbol() for r in rhs], p.prob()])
    return {"start": g.start().symbol(), "rules": rules, "lexical": lexical}


def _pcfg_from_json(d: Mapping[str, Any]) -> Any:   # an nltk.PCFG
    from nltk.grammar import PCFG, Nonterminal, ProbabilisticProduction

    prods = [ProbabilisticProduction(Nonterminal(lhs), [Nonterminal(r) for r in rhs], prob=p)
             for lhs, rhs, p in d["rules"]]
    prods += [ProbabilisticProduction(Nonterminal(lhs), [w], prob=p) for lhs, w, p in d["lexical"]]
    return PCFG(Nonterminal(d["start"]), prods)


#: A CKY back-pointer: ("w", tag) | ("b", k, B, C) | ("u", B, chain).
Back = tuple[Any, ...]
#: A chart cell: label -> (log score, back-pointer).
Cell = dict[str, tuple[float, Back]]
#: cells[i][j] over tokens[i:j] (None: not filled).
Chart = list[list[Cell | None]]


@dataclass
class _Tables:
    """A PCFG compiled for CKY: binary rules by children, unary closure, lexicon, root prior."""

    binary: dict[str, dict[str, list[tuple[str, float]]]]       # B -> C -> [(A, lp)] for A -> B C
    closure: dict[str, list[tuple[str, float, tuple[str, ...]]]]  # B -> [(A, lp, chain)]
    lexical: dict[str, dict[str, float]]                          # word -> tag -> lp
    top: dict[str, float]                                         # root label -> lp

    @classmethod
    def from_json(cls, grammar: Mapping[str, Any]) -> _Tables:
        """Tables from the JSON form of a PCFG (no nltk import: loading a model stays fast)."""
        binary: defaultdict[str, defaultdict[str, list[tuple[str, float]]]] = defaultdict(lambda: defaultdict(list))
        unary: dict[str, list[tuple[str, float]]] = defaultdict(list)   # child -> [(parent, lp)]
        lexical: dict[str, dict[str, float]] = defaultdict(dict)        # word -> tag -> lp
        top: dict[str, float] = {}
        start = grammar["start"]
        for lhs, rhs, prob in grammar["rules"]:
            lp = math.log(prob)
            if lhs == start:
                top[rhs[0]] = lp
            elif len(rhs) == 1:
                unary[rhs[0]].append((lhs, lp))
            elif len(rhs) == 2:
                binary[rhs[0]][rhs[1]].append((lhs, lp))
            else:  # cannot happen after chomsky_normal_form
                raise ModelError(f"production {lhs} -> {' '.join(rhs)} is not binary")
        for tag, word, prob in grammar["lexical"]:
            lexical[word][tag] = math.log(prob)
        # max-product unary closure: best[(A, B)] = (lp, chain of labels from A down to above B)
        best: dict[tuple[str, str], tuple[float, tuple[str, ...]]] = {}
        for b, lst in unary.items():
            for a, lp in lst:
                if a != b and lp > best.get((a, b), (NEG_INF,))[0]:
                    best[(a, b)] = (lp, (a,))
        changed = True
        while changed:  # relax over the small unary graph; probabilities < 1 keep paths simple
            changed = False
            for (a, b), (lp1, ch1) in list(best.items()):
                for (c, a2), (lp2, ch2) in list(best.items()):
                    if a2 != a or c == b or b in ch2:
                        continue
                    sc = lp1 + lp2
                    if sc > best.get((c, b), (NEG_INF,))[0] + 1e-12:
                        best[(c, b)] = (sc, ch2 + ch1)
                        changed = True
        closure: defaultdict[str, list[tuple[str, float, tuple[str, ...]]]] = defaultdict(list)
        for (a, b), (lp, chain) in best.items():
            closure[b].append((a, lp, chain))
        return cls({b: dict(cs) for b, cs in binary.items()}, dict(closure), dict(lexical), top)


# --- the parser ----------------------------------------------------------------------
class UtteranceParser:
    """PCFG parser of utterances into (unannotated) phrase trees.

    ``UtteranceParser().fit(trees)`` induces the grammar; ``parse(utterance)``
    returns a :class:`Phrase` with ``groundings`` None everywhere. Besides the
    main grammar (``horz``, ``vert``) it keeps coarser back-off grammars
    (``backoff``, by default one without Markov context or parent annotation),
    tried in order when the finer one has no parse.
    """

    def __init__(self, horz: int | None = 1, vert: int = 2, cache_size: int = 4096,
                 backoff: Sequence[tuple[int | None, int]] = ((0, 0),)):
        self.horz = horz
        self.vert = vert
        self.cache_size = cache_size
        #: (horz, vert) of each grammar, tried in order: the fine grammar first, then coarser ones
        self.levels: list[tuple[int | None, int]] = [(horz, vert)] + [
            (h, v) for h, v in backoff if (h, v) != (horz, vert)]
        self._grammar_json: list[dict[str, Any]] = []   # one PCFG per level, as JSON (see _pcfg_to_json)
        self._grammars: list[Any] | None = None         # the same as nltk.PCFG objects, built on demand
        self.word_tag_counts: dict[str, dict[str, int]] = {}
        self.tag_counts: dict[str, int] = {}
        self.root_labels: dict[str, int] = {}
        self.unknown: UnknownWordModel | None = None
        self._tables: list[_Tables] = []
        self._cache: OrderedDict[tuple[str, ...], Phrase] = OrderedDict()
        self.stats: Counter[str] = Counter()   # parses, cache_hits, backoff, filler, fallback

    # --- training ----------------------------------------------------------------
    def fit(self, trees: Iterable[Phrase]) -> UtteranceParser:
        import nltk
        from nltk.grammar import Nonterminal, Production

        trees = list(trees)
        if not trees:
            raise DCGError("cannot fit a parser on no trees")
        productions: list[list[Any]] = [[] for _ in self.levels]   # nltk Productions
        word_tag: defaultdict[str, Counter[str]] = defaultdict(Counter)
        roots: Counter[str] = Counter()
        sentences: list[list[tuple[str, str]]] = []
        for tree in trees:
            for lv, (horz, vert) in enumerate(self.levels):
                t = tree.to_nltk()
                t.chomsky_normal_form(factor="right", horzMarkov=horz, vertMarkov=vert)
                productions[lv].append(Production(Nonterminal(START), [Nonterminal(t.label())]))
                productions[lv].extend(t.productions())
            roots[tree.label] += 1
            sent = [(w.text, w.pos) for w in tree.leaves()]
            sentences.append(sent)
            for w, pos in sent:
                word_tag[w][pos] += 1
        self._grammars = [nltk.induce_pcfg(Nonterminal(START), prods) for prods in productions]
        self._grammar_json = [_pcfg_to_json(g) for g in self._grammars]
        self.word_tag_counts = {w: dict(c) for w, c in sorted(word_tag.items())}
        tc: Counter[str] = Counter()
        for c in word_tag.values():
            tc.update(c)
        self.tag_counts = dict(sorted(tc.items()))
        self.root_labels = dict(roots.most_common())
        wc = Counter({w: sum(c.values()) for w, c in word_tag.items()})
        self.unknown = UnknownWordModel.fit(sentences, wc)
        self._compile()
        return self

    @property
    def grammars(self) -> list[Any]:
        """The model: one :class:`nltk.PCFG` per level (main grammar first)."""
        if self._grammars is None:
            self._grammars = [_pcfg_from_json(g) for g in self._grammar_json]
        return self._grammars

    @property
    def grammar(self) -> Any:
        """The main (finest) :class:`nltk.PCFG`; None before fitting."""
        return self.grammars[0] if self._grammar_json else None

    def _compile(self) -> None:
        self._tables = [_Tables.from_json(g) for g in self._grammar_json]
        self._lexical = self._tables[0].lexical
        tagtot = self.tag_counts
        card: Counter[str] = Counter()
        for w, c in self.word_tag_counts.items():
            if is_cardinal(w):
                card.update(c)
        self._cardinal_lex = {t: math.log(n / tagtot[t]) for t, n in card.items()}
        total = sum(tagtot.values())
        self._log_tag_prior = {t: math.log(n / total) for t, n in tagtot.items()}
        self._root_default = max(self.root_labels, key=lambda k: (self.root_labels[k], k), default="S")
        self._cache.clear()

    # --- lexical scores --------------------------------------------------------------
    def _emissions(self, tokens: Sequence[str], i: int) -> dict[str, float]:
        w = tokens[i]
        lex = self._lexical.get(w)
        if lex:
            return lex
        if is_cardinal(w) and self._cardinal_lex:
            return self._cardinal_lex
        if self.unknown is None:
            raise ModelError("the parser is not fitted; call fit(trees) or load(dir)")
        post = self.unknown.posterior(tokens, i)
        # P(w | t) ∝ P(t | w) / P(t); P(w) is the same for every tree, so any constant will do.
        return {t: math.log(p) - self._log_tag_prior[t] - 6.0
                for t, p in post.items() if t in self._log_tag_prior}

    def tag_candidates(self, tokens: Sequence[str], i: int) -> dict[str, float]:
        """Log emission score per candidate tag of token ``i`` (for inspection and tests)."""
        return dict(self._emissions(tokens, i))

    def is_known(self, word: str) -> bool:
        return word in self._lexical

    # --- CKY ---------------------------------------------------------------------------
    def _chart(self, tokens: Sequence[str], tables: _Tables) -> tuple[Chart, Chart]:
        n = len(tokens)
        binary, closure = tables.binary, tables.closure
        # cells map label -> (score, back); back: ("w", tag) | ("b", k, B, C) | ("u", B, chain)
        base: Chart = [[None] * (n + 1) for _ in range(n + 1)]
        full: Chart = [[None] * (n + 1) for _ in range(n + 1)]

        def close(i: int, j: int, cell: Cell) -> None:
            out = dict(cell)
            for b, (sb, _) in cell.items():
                for a, lp, chain in closure.get(b, ()):
                    sc = sb + lp
                    cur = out.get(a)
                    if cur is None or sc > cur[0]:
                        out[a] = (sc, ("u", b, chain))
            base[i][j] = cell
            full[i][j] = out

        for i in range(n):
            close(i, i + 1, {t: (lp, ("w", t)) for t, lp in self._emissions(tokens, i).items()})
        for span in range(2, n + 1):
            for i in range(n - span + 1):
                j = i + span
                cell: Cell = {}
                for k in range(i + 1, j):
                    left, right = full[i][k], full[k][j]
                    if not left or not right:
                        continue
                    for b, (sb, _) in left.items():
                        rules = binary.get(b)
                        if rules is None:
                            continue
                        for c, (sc, _) in right.items():
                            parents = rules.get(c)
                            if parents is None:
                                continue
                            s0 = sb + sc
                            for a, lp in parents:
                                sa = s0 + lp
                                cur = cell.get(a)
                                if cur is None or sa > cur[0]:
                                    cell[a] = (sa, ("b", k, b, c))
                close(i, j, cell)
        return base, full

    def _build(self, tokens: Sequence[str], base: Chart, full: Chart, i: int, j: int, label: str,
               use_base: bool = False) -> list[Node]:
        """Nodes for ``label`` over tokens[i:j] (binarisation nodes are spliced into a list)."""
        cell = (base if use_base else full)[i][j]
        assert cell is not None   # the back-pointers lead only to filled cells
        _, back = cell[label]
        if back[0] == "u":
            _, b, chain = back
            nodes = self._build(tokens, base, full, i, j, b, use_base=True)
            for lab in reversed(chain):       # chain runs from the top label down
                nodes = self._wrap(lab, nodes)
            return nodes
        if back[0] == "w":
            return [Word(_base_label(back[1]), tokens[i])]
        _, k, b, c = back
        kids = self._build(tokens, base, full, i, k, b) + self._build(tokens, base, full, k, j, c)
        return self._wrap(label, kids)

    @staticmethod
    def _wrap(label: str, kids: list[Node]) -> list[Node]:
        if "|" in label:          # a binarisation node: splice its children into the parent
            return kids
        return [Phrase(_base_label(label), tuple(kids))]

    @staticmethod
    def _best_root(full: Chart, n: int, top: Mapping[str, float]) -> str | None:
        cell = full[0][n]
        if not cell:
            return None
        best, best_s = None, NEG_INF
        for a, (sa, _) in cell.items():
            if a in top and sa + top[a] > best_s:
                best, best_s = a, sa + top[a]
        return best

    def _parse_core(self, tokens: Sequence[str]) -> Phrase | None:
        for level, tables in enumerate(self._tables):
            base, full = self._chart(tokens, tables)
            root = self._best_root(full, len(tokens), tables.top)
            if root is None:
                continue
            if level:
                self.stats["backoff"] += 1
            nodes = self._build(tokens, base, full, 0, len(tokens), root)
            if len(nodes) == 1 and isinstance(nodes[0], Phrase):
                return nodes[0]
            return Phrase(self._root_default, tuple(nodes))
        return None

    def _fallback(self, tokens: Sequence[str]) -> Phrase:
        """Root over the fewest, best-scoring chart fragments covering the tokens."""
        base, full = self._chart(tokens, self._tables[-1])
        n = len(tokens)
        # best[j]: (fragments, -score, (i, label)) of the best cover of tokens[:j]
        best: list[tuple[int, float, tuple[int, str] | None] | None] = [(0, 0.0, None)] + [None] * n
        for j in range(1, n + 1):
            for i in range(j):
                bi, cell = best[i], full[i][j]
                if bi is None or not cell:
                    continue
                cands = [(sa, a) for a, (sa, _) in cell.items() if "|" not in a]
                if not cands:
                    continue
                sa, a = max(cands)
                cand = (bi[0] + 1, bi[1] - sa, (i, a))
                bj = best[j]
                if bj is None or cand[:2] < bj[:2]:
                    best[j] = cand
        frags = []
        j = n
        while j > 0:
            bj = best[j]
            assert bj is not None and bj[2] is not None   # every token is a one-word fragment at least
            i, a = bj[2]
            frags.append(self._build(tokens, base, full, i, j, a))
            j = i
        kids = [node for frag in reversed(frags) for node in frag]
        if len(kids) == 1 and isinstance(kids[0], Phrase):
            return kids[0]
        return Phrase(self._root_default, tuple(kids))

    def _parse_fillers(self, tokens: Sequence[str]) -> Phrase | None:
        keep = [i for i, w in enumerate(tokens) if w not in FILLER_WORDS]
        if len(keep) == len(tokens) or not keep:
            return None
        core = self._parse_core([tokens[i] for i in keep])
        if core is None:
            return None
        placed: list[tuple[int, Node]] = []
        pos = 0
        for c in core.children:       # where each child of the root starts in the full utterance
            placed.append((keep[pos], c))
            pos += 1 if isinstance(c, Word) else len(c.leaves())
        kept = set(keep)
        placed += [(i, Word(self._filler_tag(tokens, i), tokens[i]))
                   for i in range(len(tokens)) if i not in kept]
        return Phrase(core.label, tuple(node for _, node in sorted(placed, key=lambda x: x[0])))

    def _filler_tag(self, tokens: Sequence[str], i: int) -> str:
        lex = self._lexical.get(tokens[i])
        if lex:
            return _base_label(max(lex, key=lex.__getitem__))
        return FILLER_WORDS.get(tokens[i], "UH")

    def _flat_tag(self, tokens: Sequence[str], i: int) -> str:
        em = self._emissions(tokens, i)
        return _base_label(max(em, key=em.__getitem__)) if em else "NN"

    # --- public API ---------------------------------------------------------------------
    def parse_tokens(self, tokens: Sequence[str]) -> Phrase:
        """Parse a token list; the leaves of the result are exactly ``tokens``."""
        if not self._tables:
            raise ModelError("the parser is not fitted; call fit(trees) or load(dir)")
        key = tuple(tokens)
        if not key:
            raise DCGError("cannot parse an empty utterance")
        hit = self._cache.get(key)
        if hit is not None:
            self._cache.move_to_end(key)
            self.stats["cache_hits"] += 1
            return hit
        self.stats["parses"] += 1
        tree: Phrase | None = None
        if len(key) <= MAX_TOKENS:
            tree = self._parse_core(key)
            if tree is None:
                tree = self._parse_fillers(key)
                if tree is not None:
                    self.stats["filler"] += 1
            if tree is None:
                self.stats["fallback"] += 1
                tree = self._fallback(key)
        else:
            self.stats["fallback"] += 1
            tree = Phrase(self._root_default,
                          tuple(Word(self._flat_tag(key, i), w) for i, w in enumerate(key)))
        if self.cache_size:
            self._cache[key] = tree
            if len(self._cache) > self.cache_size:
                self._cache.popitem(last=False)
        return tree

    def parse(self, utterance: str) -> Phrase:
        """Parse a raw utterance (tokenised with :func:`dcg.text.tokenize`)."""
        tokens = normalize_tokens(utterance)
        if not tokens:
            raise DCGError(f"cannot parse {utterance!r}: it has no words")
        return self.parse_tokens(tokens)

    def clear_cache(self) -> None:
        self._cache.clear()

    # --- persistence ----------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        if self.unknown is None:
            raise ModelError("the parser is not fitted; call fit(trees) or load(dir)")
        return {"format": FORMAT, "version": VERSION,
                "settings": {"horz": self.horz, "vert": self.vert, "cache_size": self.cache_size,
                             "levels": [list(lv) for lv in self.levels]},
                "grammars": self._grammar_json,
                "word_tag_counts": self.word_tag_counts, "tag_counts": self.tag_counts,
                "root_labels": self.root_labels, "unknown": self.unknown.to_json()}

    @classmethod
    def from_json(cls, d: Any) -> UtteranceParser:   # parsed JSON, checked here
        if not isinstance(d, dict) or d.get("format") != FORMAT or d.get("version") != VERSION:
            got = (d.get("format"), d.get("version")) if isinstance(d, dict) else (type(d).__name__,)
            raise ModelError(f"not a {FORMAT} v{VERSION} parser model (got {got})")
        try:
            s = d["settings"]
            self = cls(horz=s["horz"], vert=s["vert"], cache_size=s["cache_size"])
            self.levels = [tuple(lv) for lv in s["levels"]]
            self._grammar_json = list(d["grammars"])
            self.word_tag_counts = d["word_tag_counts"]
            self.tag_counts = d["tag_counts"]
            self.root_labels = d["root_labels"]
            self.unknown = UnknownWordModel.from_json(d["unknown"])
        except (KeyError, TypeError, ValueError) as e:
            raise ModelError(f"damaged parser model: {type(e).__name__}: {e}") from None
        self._compile()
        return self

    def save(self, directory: str | os.PathLike[str]) -> Path:
        """Write ``parser.json`` (and a readable ``grammar.pcfg``) into ``directory``."""
        from .world import atomic_write_text

        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        atomic_write_text(d / "parser.json", json.dumps(self.to_json(), sort_keys=True) + "\n")
        atomic_write_text(d / "grammar.pcfg", "\n\n".join(str(g) for g in self.grammars) + "\n")
        return d / "parser.json"

    @classmethod
    def load(cls, directory: str | os.PathLike[str]) -> UtteranceParser:
        """Read a parser saved with :meth:`save` (a directory, or its parser.json)."""
        path = Path(directory)
        if path.is_dir():
            path = path / "parser.json"
        from .readers import load_model_json

        data = load_model_json(path, what="parser model",
                               missing=f"{path}: no parser model here (expected parser.json)",
                               damaged="cannot read the parser model", fix="retrain the model (dcg train)")
        try:
            return cls.from_json(data)
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as e:
            raise ModelError(f"{path}: damaged parser model ({type(e).__name__}: {e}); retrain the "
                             "model (dcg train)") from None


# --- evaluation ------------------------------------------------------------------------
def brackets(tree: Phrase) -> Counter[tuple[str, int, int]]:
    """Labelled phrase spans ``(label, start, end)`` (preterminals excluded), as a multiset."""
    out: Counter[tuple[str, int, int]] = Counter()

    def walk(p: Phrase, start: int) -> int:
        pos = start
        for c in p.children:
            if isinstance(c, Word):
                pos += 1
            else:
                pos = walk(c, pos)
        out[(p.label, start, pos)] += 1
        return pos

    walk(tree, 0)
    return out


def bracket_counts(gold: Phrase, pred: Phrase) -> tuple[int, int, int]:
    """(matched, gold brackets, predicted brackets)."""
    g, p = brackets(gold), brackets(pred)
    return sum((g & p).values()), sum(g.values()), sum(p.values())


def bracket_f1(gold: Phrase, pred: Phrase) -> float:
    """Labelled bracket F1 of one predicted tree against the gold tree."""
    m, ng, np_ = bracket_counts(gold, pred)
    if ng + np_ == 0:
        return 1.0
    return 2 * m / (ng + np_)


def corpus_bracket_f1(pairs: Iterable[tuple[Phrase, Phrase]]) -> dict[str, float]:
    """Micro-averaged labelled bracket precision, recall, F1 and exact-match rate."""
    m = ng = np_ = exact = n = 0
    for gold, pred in pairs:
        a, b, c = bracket_counts(gold, pred)
        m, ng, np_ = m + a, ng + b, np_ + c
        exact += int(a == b == c)
        n += 1
    p = m / np_ if np_ else 0.0
    r = m / ng if ng else 0.0
    return {"precision": p, "recall": r, "f1": (2 * p * r / (p + r)) if p + r else 0.0,
            "exact": exact / n if n else 0.0, "trees": n}
