"""World-aware chunk parsing, and meaning-guided annotation with the same brackets.

Two entry points share one bracketer:

* :func:`chunk_parse` (utterance, world) -> an unannotated phrase tree: the
  grounder's default parser in the Astrobee domain;
* :func:`annotate_meaning` (utterance, world, intended meaning) -> the same
  tree with every phrase grounded: how examples written by other writers
  become corpus trees.

Parsing and annotation bracket identically, so a model is trained on exactly
the trees it will meet. The rule-based annotator of the controlled fragment
(:func:`dcg.fragment.annotate`) brackets only the corpus's own
constructions. People say far more ("I need you in the us lab", "hand me the
drill out of the bag", "there's a hatch between unity and destiny", "where is
the drill?"), so examples written by other writers are annotated here, from
their intended root meaning, which the writer gave:

1. If the fragment annotator covers the utterance and its root equals the
   meaning, its tree is kept (one convention for the fragment).
2. Otherwise the utterance is chunked: *mentions* of the world's objects (by
   name, alias, part of a name, type, plural type, a typo of a long name, and
   "you" for the robot) become noun phrases grounded to every object they may
   denote; a spatial modifier after an object mention ("to the left of the
   laptop", "in the toolbox", "out of the cupola") makes a modified NP
   grounded to exactly the objects for which the relation holds in the world;
   two mentions joined by "and" form one NP grounding both; a preposition
   before an NP forms a PP (goal prepositions ground the object, "in" /
   "inside" / "from" / "out of" ground ``region(inside, X)``).
3. The root phrase holds the chunks and every other word (verbs, modals,
   negation, fillers, call signs) as its own words, and grounds the meaning.
   Its label follows the form: ``SBARQ`` (wh-question), ``SQ`` (an auxiliary
   or modal first), ``VP`` (an imperative verb first), ``INTJ`` (no mention
   and no verb) or ``S``.

Flat roots are deliberate: the DCG's root factor then sees the words that
decide what kind of utterance it is ("don't", "where", "need", "thanks") next
to its children's groundings, and the parser induced from these trees covers
unseen word orders. An example is refused (:class:`AnnotationError`) when a
mention the meaning needs is missing or does not pick out its object, so only
examples whose trees are right are kept.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Iterable, Sequence

from .fragment import AnnotationError, annotate, relation_holds
from .lexicon import COMMAND_VERBS, TYPE_SYNONYMS, is_english_word, pos_of, word_classes
from .space import CONTAINER_TYPES
from .symbols import Symbol
from .text import tokenize, within_one_edit
from .tree import Phrase, Word
from .world import World

__all__ = ["annotate_meaning", "chunk_parse", "find_mentions", "Mention", "CHUNKER_VERSION"]

#: Bumped whenever the brackets change: a model is trained on one version's trees, and
#: :class:`train.grounder.Grounder` refuses to parse with another (retrain the model).
CHUNKER_VERSION = 1

# --- mentions -------------------------------------------------------------------------------
#: Words that may follow a capsule's name without changing it ("the harmony module").
CAPSULE_SUFFIXES = frozenset("capsule module node lab laboratory segment section area room bay".split())
#: Words before a mention that belong to its NP.
DETERMINERS = frozenset("the a an this that our my your its their his her".split())
#: Name words too generic to identify an object on their own.
GENERIC_NAME_WORDS = frozenset("the of and module capsule node lab laboratory experiment "
                               "international station crew science outpost".split())
ROBOT_WORDS = frozenset("you yourself u ya".split())


@dataclass(frozen=True)
class Mention:
    """Tokens [start, end) that name objects of the world (all of ``ids``)."""

    start: int
    end: int
    ids: frozenset[str]
    kind: str            # "capsule", "object" or "robot"


def _squash(tokens: Iterable[str]) -> str:
    """Tokens as one key: "node 3" = "node3", "i-hab" = "ihab", "kibo's" = "kibo"."""
    text = "".join(tokens)
    if text.endswith("'s"):
        text = text[:-2]
    return text.replace("-", "").replace("'", "")


class _Names:
    """Every way the annotator recognises a world object."""

    def __init__(self, world: World):
        self.world = world
        self.exact: dict[str, set[str]] = {}      # squashed name -> ids
        self.max_len = 1
        self.part: dict[str, set[str]] = {}       # distinctive name word -> capsule ids
        for o in world.objects:
            if o.id == world.robot:
                names = set(o.all_names())
            elif o.is_capsule:
                names = set(o.all_names()) | {o.id.replace("_", " ")}
            else:
                t = o.type.replace("_", " ")
                names = set(o.names) | {t, t + "s", t + "es"} | set(TYPE_SYNONYMS.get(o.type, ()))
            for n in names:
                toks = n.split()
                self.max_len = max(self.max_len, len(toks))
                self.exact.setdefault(_squash(toks), set()).add(o.id)
            if o.is_capsule:
                for n in o.all_names():
                    for w in n.split():
                        if w not in GENERIC_NAME_WORDS and pos_of(w) != "CD":   # not "the one"
                            self.part.setdefault(w, set()).add(o.id)

    def lookup(self, tokens: Sequence[str]) -> set[str]:
        key = _squash(tokens)
        hit = self.exact.get(key)
        if hit:
            return hit
        if len(tokens) == 1 and len(key) >= 5 and not is_english_word(tokens[0]):
            found: set[str] = set()
            for name, ids in self.exact.items():
                if " " not in name and within_one_edit(key, name):
                    found |= ids
            return found
        return set()


def find_mentions(tokens: Sequence[str], world: World) -> list[Mention]:
    """Mentions of world objects, longest first, left to right, not overlapping."""
    names = _Names(world)
    out: list[Mention] = []
    i, n = 0, len(tokens)
    while i < n:
        best: tuple[int, set[str]] | None = None
        for k in range(min(names.max_len + 1, n - i), 0, -1):
            ids = names.lookup(tokens[i:i + k])
            if ids:
                best = (k, ids)
                break
        if best is None and tokens[i] in names.part:
            # part of a capsule's name ("the japanese module"): the words that follow
            # must be name words of the same capsule or generic suffixes
            ids = set(names.part[tokens[i]])
            k = 1
            while i + k < n and (tokens[i + k] in CAPSULE_SUFFIXES
                                 or ids & names.part.get(tokens[i + k], set())):
                ids &= names.part.get(tokens[i + k], ids)
                k += 1
            if len(ids) == 1:
                best = (k, ids)
        if best is None and tokens[i] in ROBOT_WORDS and world.robot:
            best = (1, {world.robot})
        if best is None:
            i += 1
            continue
        k, ids = best
        end = i + k
        first = world[next(iter(ids))]
        kind = "robot" if ids == {world.robot} else "capsule" if first.is_capsule else "object"
        if kind == "capsule":
            while end < n and tokens[end] in CAPSULE_SUFFIXES:
                end += 1
        out.append(Mention(i, end, frozenset(ids), kind))
        i = end
    return out


# --- building the tree -----------------------------------------------------------------------
def _sym(cls: str, *args: str) -> Symbol:
    return Symbol.make(cls, *args)


def _P(label: str, syms: Iterable[Symbol], *kids: Phrase | Word) -> Phrase:
    return Phrase(label, tuple(kids), tuple(sorted(set(syms))))


def _objects(ids: Iterable[str]) -> list[Symbol]:
    return [_sym("object", x) for x in sorted(ids)]


def _name_word(tok: str) -> Word:
    tag = pos_of(tok)
    return Word("CD" if tag == "CD" else "JJ" if tag == "JJ" else "NN", tok)


#: Spatial wordings after an object mention: token sequence -> relation.
_SPATIAL = [
    (("to", "the", "left", "of"), "left"), (("on", "the", "left", "of"), "left"),
    (("to", "the", "right", "of"), "right"), (("on", "the", "right", "of"), "right"),
    (("left", "of"), "left"), (("right", "of"), "right"),
    (("in", "front", "of"), "front"), (("on", "top", "of"), "above"),
    (("out", "of"), "inside"), (("out", "from"), "inside"), (("inside", "of"), "inside"),
    (("next", "to"), "near"), (("close", "to"), "near"),
    (("behind",), "back"), (("above",), "above"), (("over",), "above"), (("below",), "below"),
    (("under",), "below"), (("underneath",), "below"), (("beneath",), "below"),
    (("near",), "near"), (("beside",), "near"), (("by",), "near"),
    (("in",), "inside"), (("inside",), "inside"), (("within",), "inside"), (("from",), "inside"),
]
#: Words that may stand between an object and its spatial modifier ("the drill that's ...").
_LINKERS = frozenset("that which that's thats is sitting located lying floating placed stowed "
                     "kept stored right just currently sits lies".split())
#: A linker sequence must not be only a copula: "the camera is in columbus" states a place.
_COPULAS = frozenset("is sits lies 's are was".split())
#: Words that state where something is (see ``_Builder._predicates_a_place``).
PLACE_PREDICATES = frozenset("is are was were 's be been being left put placed moved stowed kept stored "
                             "found lives sits stays belongs goes relocated transferred stashed isn't "
                             "there's it's where's".split())
#: Words that open a negated command.
NEGATED_IMPERATIVES = frozenset("don't dont do never".split())
#: Nouns of a spatial relation ("on the left").
_RELATION_NOUNS = {"left": "left", "right": "right", "front": "front", "back": "back"}
#: Words and word pairs that take back what was just said.
CORRECTION_WORDS = frozenset({"correction", "correcting"})
CORRECTION_PAIRS = frozenset({("i", "mean"), ("i", "meant"), ("no", "wait"), ("wait", "no"),
                              ("no", "no"), ("uh", "no"), ("oops", "no"), ("er", "no"), ("scratch", "that"),
                              ("make", "that"), ("or", "rather"), ("sorry", "no"), ("no", "sorry"),
                              ("actually", "no"), ("disregard", "that"), ("belay", "that")})
#: Prepositions before an NP, and whether they ground ``region(inside, X)`` instead of X.
_INSIDE_PREPS = frozenset({"in", "inside", "within", "from"})
_TWO_WORD_PREPS = frozenset({("out", "of"), ("up", "to"), ("over", "to"), ("inside", "of"),
                             ("on", "to"), ("in", "to"), ("down", "to"), ("across", "to"),
                             ("from", "inside"), ("out", "from")})


class _Builder:
    def __init__(self, tokens: list[str], world: World, meaning: Symbol | None, asks: bool = False):
        self.asks = asks      # the text ends with a question mark
        self.t = tokens
        self.n = len(tokens)
        self.world = world
        self.meaning = meaning
        self.mentions = find_mentions(tokens, world)

    def np(self, m: Mention, det_start: int) -> Phrase:
        kids: list[Phrase | Word] = [Word("PRP$" if pos_of(w) == "PRP$" else "DT", w)
                                     for w in self.t[det_start:m.start]]
        if m.kind == "robot" and self.t[m.start] in ROBOT_WORDS:
            kids.append(Word("PRP", self.t[m.start]))
        else:
            kids += [_name_word(w) for w in self.t[m.start:m.end]]
        return _P("NP", _objects(m.ids), *kids)

    def build(self) -> Phrase:
        t, world = self.t, self.world
        # 1. NPs with their determiners, keyed by start token
        chunks: dict[int, tuple[int, Phrase, Mention]] = {}   # start -> (end, node, mention)
        for m in self.mentions:
            d = m.start
            while d > 0 and t[d - 1] in DETERMINERS and (d - 1) not in {c for c in chunks}:
                d -= 1
            chunks[d] = (m.end, self.np(m, d), m)
        order = sorted(chunks)
        # 2. spatial modifiers (object mentions only): attach when the relation holds; right
        #    to left, so a landmark is modified first ("the screwdriver from the toolbox in destiny")
        items = [(st, *chunks[st][:2], chunks[st][2].ids, chunks[st][2].kind) for st in order]
        i = len(items) - 2
        while i >= 0:
            st, end, node, ids, kind = items[i]
            if kind == "object":
                mod = self._modifier(end, items[i + 1])
                if mod is not None:
                    mod_node, rel, landmark, mod_end = mod
                    sel = frozenset(o for o in ids if relation_holds(world, rel, o, landmark))
                    relative = mod_node.label == "SBAR"     # "the drill that is in the bag"
                    if sel and (rel != "inside" or relative or not self._predicates_a_place()):
                        items[i] = (st, mod_end, _P("NP", _objects(sel), node, mod_node), sel, kind)
                        del items[i + 1]
            i -= 1
        merged = {st: (end, node, ids, kind) for st, end, node, ids, kind in items}
        # 3. coordination: NP and NP (both capsules or both objects)
        starts = sorted(merged)
        coord: dict[int, tuple[int, Phrase, frozenset[str], str]] = {}
        i = 0
        while i < len(starts):
            s = starts[i]
            end, node, ids, kind = merged[s]
            if i + 1 < len(starts):
                s2 = starts[i + 1]
                end2, node2, ids2, kind2 = merged[s2]
                if end + 1 == s2 and t[end] in ("and", "&") and kind == kind2 and kind != "robot":
                    both = ids | ids2
                    coord[s] = (end2, _P("NP", _objects(both), node, Word("CC", t[end]), node2), both, kind)
                    i += 2
                    continue
            coord[s] = (end, node, ids, kind)
            i += 1
        # 4. prepositions before NPs -> PPs
        pps: dict[int, tuple[int, Phrase, frozenset[str], str]] = {}
        for s in sorted(coord):
            end, node, ids, kind = coord[s]
            p = s
            preps: list[str] = []
            while p > 0 and pos_of(t[p - 1]) in ("IN", "TO") and len(preps) < 2 \
                    and not any(p - 1 < e and p - 1 >= b for b, (e, *_r) in pps.items()):
                if preps and (t[p - 1], preps[0]) not in _TWO_WORD_PREPS:
                    break
                preps.insert(0, t[p - 1])
                p -= 1
            if preps and kind != "robot":
                inside = preps[-1] in _INSIDE_PREPS or preps in (["out", "of"], ["inside", "of"])
                if preps[-1] == "between":
                    g = node.groundings or ()
                elif inside and (kind == "capsule" or self._is_place(ids)):
                    g = tuple(_sym("region", "inside", x) for x in sorted(ids))
                else:
                    g = node.groundings or ()
                words = [Word("TO" if w == "to" else "IN", w) for w in preps]
                pps[p] = (end, _P("PP", g, *words, node), ids, kind)
            else:
                pps[s] = (end, node, ids, kind)
        # 4b. "the left" / "the right" without a landmark still name a relation, as in
        #     the paper's "(NP {spatial_relation(left)} (DT the) (NN left))"
        covered = {i for st, (e, *_r) in pps.items() for i in range(st, e)}
        for i in range(self.n - 1):
            rel = _RELATION_NOUNS.get(t[i + 1])
            if t[i] == "the" and rel and i not in covered and i + 1 not in covered:
                pps[i] = (i + 2, _P("NP", [_sym("spatial_relation", rel)], Word("DT", "the"),
                                    Word("NN", t[i + 1])), frozenset(), "relation")
        # 5. the root: chunks plus every other word; what a correction retracts is one
        #    phrase grounding nothing ("go to columbus, correction, destiny")
        retract = self._retracted(pps)
        kids: list[Phrase | Word] = []
        first_word = True
        i = 0
        while i < self.n:
            if retract is not None and i == retract[0]:
                kids.append(_P("FRAG", (), *self._words_and_chunks(retract[0], retract[1], pps)))
                i = retract[1]
                first_word = False
                continue
            if i in pps:
                kids.append(pps[i][1])
                i = pps[i][0]
                first_word = False
                continue
            w = t[i]
            kids.append(Word(pos_of(w, first=first_word and w in COMMAND_VERBS), w))
            if "filler" not in word_classes(w) and "radio" not in word_classes(w):
                first_word = False
            i += 1
        kept = {s: v for s, v in pps.items() if retract is None or not retract[0] <= s < retract[1]}
        self._check(kept)
        root = () if self.meaning is None else (self.meaning,)
        label = self._label(kids)
        if self.asks and label in ("S", "INTJ"):
            label = "SQ"    # "destiny connected to columbus?" asks, it does not tell
        return _P(label, root, *kids)

    def _words_and_chunks(self, start: int, end: int, pps: dict) -> list[Phrase | Word]:
        out: list[Phrase | Word] = []
        i = start
        while i < end:
            if i in pps:
                out.append(pps[i][1])
                i = pps[i][0]
            else:
                out.append(Word(pos_of(self.t[i]), self.t[i]))
                i += 1
        return out

    def _retracted(self, pps: dict) -> tuple[int, int] | None:
        """[start, marker) of the chunks a correction takes back, if the utterance has one."""
        t = self.t
        for m in range(1, self.n):
            if t[m] in CORRECTION_WORDS or tuple(t[m:m + 2]) in CORRECTION_PAIRS:
                before = [s for s, (e, *_r) in pps.items() if e <= m]
                after = [s for s in pps if s > m]
                if not before or not after:
                    return None
                kinds_after = {pps[s][3] for s in after}
                retracted = [s for s in before if pps[s][3] in kinds_after]
                return (min(retracted), m) if retracted else None
        return None

    def _is_place(self, ids: frozenset[str]) -> bool:
        return all(self.world[x].is_capsule or self.world[x].type in CONTAINER_TYPES for x in ids)

    def _predicates_a_place(self) -> bool:
        """Whether the utterance has a word that says where something is ("is", "left",
        "moved"...): then "the wrench in I-Hab" may be the fact itself, not a description,
        so an inside-PP stays a sibling of the object. Decided from the words alone, so
        parsing and annotation bracket alike."""
        return any(w in PLACE_PREDICATES for w in self.t)

    def _modifier(self, end: int, nxt_item: tuple[int, int, Phrase, frozenset[str], str]
                  ) -> tuple[Phrase, str, str, int] | None:
        """A spatial PP between an object NP ending at ``end`` and the next NP ``nxt_item``."""
        t = self.t
        nxt, lm_end, lm_node, lm_ids, lm_kind = nxt_item
        j = end
        linkers: list[str] = []
        while j < nxt and t[j] in _LINKERS:
            linkers.append(t[j])
            j += 1
        if linkers and linkers[0] in _COPULAS:
            return None
        for seq, rel in _SPATIAL:
            k = j + len(seq)
            if tuple(t[j:k]) == seq and k == nxt:
                if len(lm_ids) != 1 or lm_kind == "robot":
                    return None
                (landmark,) = lm_ids
                words = [Word("TO" if w == "to" else "JJ" if w in ("next", "close") and len(seq) == 2
                              else "NN" if w in ("left", "right", "front", "top") else
                              "DT" if w == "the" else "IN", w) for w in seq]
                if rel == "inside":
                    g = _sym("region", "inside", landmark)
                else:
                    g = _sym("region", rel, landmark)
                pp = _P("PP", [g], *words, lm_node)
                if linkers:
                    pp = _P("VP" if linkers[0] not in ("that", "which", "that's", "thats") else "SBAR",
                            [g], *[Word(pos_of(w), w) for w in linkers], pp)
                return pp, rel, landmark, lm_end
        return None

    def _check(self, pps: dict[int, tuple[int, Phrase, frozenset[str], str]]) -> None:
        """The meaning's arguments must be mentioned, objects picked out exactly."""
        m = self.meaning
        if m is None or m.cls in ("speech_act", "ask_capabilities"):
            return
        mentioned: list[frozenset[str]] = []
        for _s, (_e, node, ids, _k) in pps.items():
            mentioned.append(ids)
            for p in node.postorder():
                objs = frozenset(str(g.args[0]) for g in p.groundings or () if g.cls == "object")
                if objs:
                    mentioned.append(objs)
        values = [a for a in m.args if isinstance(a, str) and a in self.world]
        for v in values:
            if not any(v in ids for ids in mentioned):
                raise AnnotationError(f"{' '.join(self.t)!r}: the meaning {m} needs a mention of {v!r} "
                                      f"in world {self.world.name!r}")
        if m.cls in ("action", "negated") and m.args[0] == "pickup" or m.cls in ("located", "ask_where",
                                                                                  "ask_located"):
            obj = str(m.args[1] if m.cls in ("action", "negated") else m.args[0])
            if not any(ids == {obj} for ids in mentioned):
                raise AnnotationError(f"{' '.join(self.t)!r}: no phrase picks out {obj!r} alone in world "
                                      f"{self.world.name!r} (ambiguous or unmentioned)")

    def _label(self, kids: list[Phrase | Word]) -> str:
        words = [k for k in kids if isinstance(k, Word)
                 and "filler" not in word_classes(k.text) and "radio" not in word_classes(k.text)]
        first = words[0] if words else None
        has_np = any(isinstance(k, Phrase) for k in kids)
        if first is not None and kids and kids[0] is first or (first is not None and not has_np):
            if first.pos in ("WRB", "WP", "WDT"):
                return "SBARQ"
            if first.text in NEGATED_IMPERATIVES:
                return "VP"       # "don't go in esprit" commands (not to), it does not ask
            if first.pos in ("MD", "VBZ", "VBP", "VBD") and first.text not in ("let's", "there's"):
                return "SQ"
            if first.pos == "VB":
                return "VP"
        if first is not None and first.pos in ("WRB", "WP") and kids.index(first) <= 2:
            return "SBARQ"
        if first is not None and first.pos == "VB" and kids.index(first) <= 2:
            return "VP"
        if not has_np and all(k.pos in ("UH", "RB", "NN", "JJ", "DT", "PRP", "VB", "VBP", "IN", "CC")
                              for k in kids if isinstance(k, Word)) and len(kids) <= 4:
            return "INTJ"
        return "S"


def chunk_parse(utterance: str, world: World) -> Phrase:
    """The phrase tree of ``utterance`` in ``world``, without groundings.

    The fragment's bracketing where it covers the utterance, else the chunks.
    Never raises for non-empty text (an empty utterance is an AnnotationError).
    (One phrase per sentence was tried and measured worse on free_dev and the
    written dev examples: 0.778 vs 0.844 of commands right.)
    """
    return _bracket(utterance, world, None, grounded=False).strip()


def annotate_meaning(utterance: str, world: World, meaning: Symbol | None) -> Phrase:
    """The grounded tree of ``utterance`` whose root means ``meaning`` (None: not understood).

    Raises :class:`~dcg.fragment.AnnotationError` when a mention the
    meaning needs is missing or does not pick out exactly its object.
    """
    return _bracket(utterance, world, meaning, grounded=True)


def _asks(utterance: str) -> bool:
    return utterance.rstrip().endswith("?")


def _fragment_tree(utterance: str, world: World) -> Phrase | None:
    """The fragment's tree, unless a question mark turns its statement into a question
    ("the drill is in the jem?"); a command stays a command ("astrobee, can you go to the jem?")."""
    try:
        tree = annotate(utterance, world)
    except AnnotationError:
        return None
    if _asks(utterance) and not _is_command(tree):
        return None
    return tree


def _is_command(tree: Phrase) -> bool:
    if tree.label in ("SQ", "SBARQ", "VP"):
        return True
    return (tree.label == "S" and len(tree.phrases) == 2 and not tree.words
            and tree.phrases[1].label in ("SQ", "VP") and tree.phrases[0].label == "NP"
            and len(tree.phrases[0].tokens()) == 1)      # a vocative before a command


def _bracket(utterance: str, world: World, meaning: Symbol | None, grounded: bool) -> Phrase:
    """One bracketing for parsing (``grounded=False``) and annotation: the same brackets."""
    tokens = tokenize(utterance)
    if not tokens:
        raise AnnotationError("empty utterance")
    tree = _fragment_tree(utterance, world)
    if tree is not None:
        # parsing uses the fragment's brackets whenever they cover the text, so annotation
        # does too; only the root's grounding comes from the writer's meaning
        if not grounded or tree.groundings == ((meaning,) if meaning else ()):
            return tree
        return replace(tree, groundings=() if meaning is None else (meaning,))
    return _Builder(tokens, world, meaning if grounded else None, _asks(utterance)).build()
