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

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

from .fragment import AnnotationError, annotate, relation_holds
from .lexicon import (
    COMMAND_VERBS,
    GENERIC_NAME_WORDS,
    NOT_NAME_PARTS,
    TYPE_SYNONYMS,
    is_english_word,
    numbered_names,
    pos_of,
    word_classes,
)
from .space import CONTAINER_TYPES
from .spatial import DIRECTION_ADJECTIVES, DIRECTION_SUFFIXES, extreme
from .symbols import Symbol
from .text import tokenize, within_one_edit
from .tree import Phrase, Word
from .world import World

__all__ = ["annotate_meaning", "chunk_parse", "find_mentions", "Mention", "CHUNKER_VERSION"]

#: Bumped whenever the brackets change: a model is trained on one version's trees, and
#: :class:`train.grounder.Grounder` refuses to parse with another (retrain the model).
CHUNKER_VERSION = 4   # 2: task phrases (steps, avoidance, conditions, repetition); 3: numbered names,
# no pronoun parts, clipped module names; 4: placeholder nouns ("the thing in the bag") and
# appositions ("the wrench, the one in i-hab"), a module naming an object's place ("the i-hab
# wrench"), direction adjectives ("the left drill"), longer relative clauses and side-of
# wordings, the contracted "is" ("hammer's in the crate"), "above/near X" as a place

# --- mentions -------------------------------------------------------------------------------
#: Words that may follow a capsule's name without changing it ("the harmony module").
CAPSULE_SUFFIXES = frozenset("capsule module node lab laboratory segment section area room bay".split())
#: Words before a mention that belong to its NP.
DETERMINERS = frozenset("the a an this that our my your its their his her".split())
ROBOT_WORDS = frozenset("you yourself u ya".split())
#: Nouns that stand for an object a modifier then picks out ("the one in i-hab", "the thing in
#: the bag", "whatever is in the crate"): they name nothing alone, so they are chunked only
#: where a spatial modifier follows.
PLACEHOLDER_NOUNS = frozenset("one thing things item stuff object tool thingy gadget".split())
#: Placeholders said without a determiner.
BARE_PLACEHOLDERS = frozenset({"whatever", "whatevers", "whatever's"})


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
                names |= set(numbered_names(o.id, o.type))     # "drill two" is drill_2
            for n in names:
                toks = n.split()
                self.max_len = max(self.max_len, len(toks))
                self.exact.setdefault(_squash(toks), set()).add(o.id)
            if o.is_capsule:
                for n in o.all_names():
                    for w in n.split():
                        # not "the one", and not the pronoun "i" of "i hab"
                        if w not in GENERIC_NAME_WORDS and len(w) > 1 \
                                and pos_of(w) not in NOT_NAME_PARTS:
                            self.part.setdefault(w, set()).add(o.id)

    def lookup(self, tokens: Sequence[str]) -> set[str]:
        key = _squash(tokens)
        hit = self.exact.get(key)
        if hit:
            return hit
        if len(tokens) == 1 and len(key) >= 5 and not is_english_word(tokens[0]):
            found: set[str] = set()
            clipped: set[str] = set()
            for name, ids in self.exact.items():
                if " " not in name and within_one_edit(key, name):
                    found |= ids      # a typo ("hamrony")
                elif len(name) > len(key) and name.startswith(key) and all(self.world[i].is_capsule for i in ids):
                    clipped |= ids    # a module's name clipped ("tranq", "colum")
            return found or (clipped if len(clipped) == 1 else set())
        return set()


#: The name tables of the worlds seen last, by identity (a world is immutable: an update is a
#: new world): parsing and every coverage guard look mentions up again in the same world.
_NAMES_CACHE: dict[int, tuple[World, _Names]] = {}
_NAMES_CACHE_SIZE = 16


def _names_of(world: World) -> _Names:
    hit = _NAMES_CACHE.get(id(world))
    if hit is not None and hit[0] is world:
        return hit[1]
    names = _Names(world)
    if len(_NAMES_CACHE) >= _NAMES_CACHE_SIZE:
        _NAMES_CACHE.pop(next(iter(_NAMES_CACHE)))
    _NAMES_CACHE[id(world)] = (world, names)
    return names


def find_mentions(tokens: Sequence[str], world: World) -> list[Mention]:
    """Mentions of world objects, longest first, left to right, not overlapping."""
    names = _names_of(world)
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
    return Word("CD" if tag == "CD" else "JJ" if tag == "JJ" or tok in DIRECTION_ADJECTIVES else "NN", tok)


#: Spatial wordings after an object mention: token sequence -> relation.
_SPATIAL = [
    (("on", "the", "left", "hand", "side", "of"), "left"), (("on", "the", "right", "hand", "side", "of"), "right"),
    (("to", "the", "left", "side", "of"), "left"), (("on", "the", "left", "side", "of"), "left"),
    (("to", "the", "right", "side", "of"), "right"), (("on", "the", "right", "side", "of"), "right"),
    (("at", "the", "left", "of"), "left"), (("at", "the", "right", "of"), "right"),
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
                     "kept stored right just currently sits lies here there with us me now still "
                     "somewhere hanging mounted attached fixed resting parked sat strapped".split())
#: A linker sequence must not be only a copula: "the camera is in columbus" states a place.
_COPULAS = frozenset("is sits lies 's are was".split())
#: Words that state where something is (see ``_Builder._predicates_a_place``).
PLACE_PREDICATES = frozenset("is are was were 's be been being left put placed moved stowed kept stored "
                             "found lives sits stays belongs goes relocated transferred stashed isn't "
                             "there's it's where's".split())
#: Words that open a negated command.
NEGATED_IMPERATIVES = frozenset("don't dont do never".split())
#: One-word prepositions that name a relation to an object ("above the laptop"); not "by" ("swing
#: by harmony") nor "over" ("over to the jem").
_RELATION_PREPS = {"above": "above", "below": "below", "under": "below", "underneath": "below",
                   "beneath": "below", "behind": "back", "near": "near", "beside": "near"}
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
    def __init__(self, tokens: list[str], world: World, meaning: tuple[Symbol, ...] | None,
                 asks: bool = False):
        self.asks = asks      # the text ends with a question mark
        self.t = tokens
        self.n = len(tokens)
        self.world = world
        self.meaning = meaning     # the root's grounding set (None: parsing, nothing to check)
        self.mentions = find_mentions(tokens, world)
        self.task_phrases = 0      # how many task phrases the bracketing made

    def np(self, m: Mention, det_start: int) -> Phrase:
        kids: list[Phrase | Word] = [Word("PRP$" if pos_of(w) == "PRP$" else "JJ" if w == "other" else "DT", w)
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
            m = self._directed(m)
            d = m.start
            while d > 0 and (d - 1) not in chunks and (
                    t[d - 1] in DETERMINERS or t[d - 1] == "other" and d > 1 and t[d - 2] in DETERMINERS):
                d -= 1      # "the other wrench"
            chunks[d] = (m.end, self.np(m, d), m)
        self._placeholders(chunks)
        order = sorted(chunks)
        items = [(st, *chunks[st][:2], chunks[st][2].ids, chunks[st][2].kind) for st in order]
        # 1b. a module naming where an object is ("the i-hab wrench", "the columbus camera")
        i = 0
        while i + 1 < len(items):
            st, end, node, ids, kind = items[i]
            st2, end2, node2, ids2, kind2 = items[i + 1]
            if kind == "capsule" and kind2 == "object" and end == st2 and len(ids) == 1:
                (place,) = ids
                sel = frozenset(o for o in ids2 if relation_holds(world, "inside", o, place))
                if sel:
                    items[i] = (st, end2, _P("NP", _objects(sel), node, node2), sel, "object")
                    del items[i + 1]
            i += 1
        # 2. spatial modifiers (object mentions and placeholders only): attach when the relation
        #    holds; right to left, so a landmark is modified first ("the screwdriver from the
        #    toolbox in destiny")
        i = len(items) - 2
        while i >= 0:
            st, end, node, ids, kind = items[i]
            if kind in ("object", "placeholder"):
                mod = self._modifier(end, items[i + 1], relative=kind == "placeholder" and t[st] in BARE_PLACEHOLDERS)
                if mod is not None:
                    mod_node, rel, landmark, mod_end = mod
                    sel = frozenset(o for o in ids if o != landmark and relation_holds(world, rel, o, landmark))
                    relative = mod_node.label == "SBAR" or kind == "placeholder"   # "the drill that is in the bag"
                    if sel and (rel != "inside" or relative or not self._predicates_a_place()):
                        items[i] = (st, mod_end, _P("NP", _objects(sel), node, mod_node), sel, "object")
                        del items[i + 1]
            i -= 1
        # a placeholder no modifier picked out names nothing: its words stay the root's
        items = [item for item in items if item[4] != "placeholder"]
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
                elif kind == "object" and len(preps) == 1 and preps[0] in _RELATION_PREPS and len(ids) == 1:
                    # "it should be just above the laptop": a place by the laptop, as the
                    # fragment grounds it, though no object NP before it takes it as a modifier
                    g = (_sym("region", _RELATION_PREPS[preps[0]], next(iter(ids))),)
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
            noun_rel = _RELATION_NOUNS.get(t[i + 1])
            if t[i] == "the" and noun_rel and i not in covered and i + 1 not in covered:
                pps[i] = (i + 2, _P("NP", [_sym("spatial_relation", noun_rel)], Word("DT", "the"),
                                    Word("NN", t[i + 1])), frozenset(), "relation")
        # 4c. task phrases: conditions, avoidance, repetition, then the steps of a sequence
        pps = _TaskLayer(self, pps).build()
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
        root = self.meaning or ()
        label = self._label(kids)
        if self.asks and label in ("S", "INTJ"):
            label = "SQ"    # "destiny connected to columbus?" asks, it does not tell
        return _P(label, root, *kids)

    def _words_and_chunks(self, start: int, end: int, pps: Chunks) -> list[Phrase | Word]:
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

    def _retracted(self, pps: Chunks) -> tuple[int, int] | None:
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
        "moved", the "'s" of "hammer's in the crate"...): then "the wrench in I-Hab" may be
        the fact itself, not a description, so an inside-PP stays a sibling of the object.
        Decided from the words alone, so parsing and annotation bracket alike."""
        return any(w in PLACE_PREDICATES or self._contracted_is(i) for i, w in enumerate(self.t))

    def _contracted_is(self, i: int) -> bool:
        """Whether token i's "'s" is "is" ("the hammer's in the crate", "laptop's sitting in the
        jem"), not a possessive ("the laptop's left side"): a place word follows it."""
        t = self.t
        return t[i].endswith("'s") and i + 1 < self.n and (
            t[i + 1] in _INSIDE_PREPS or t[i + 1] in ("at", "on", "inside", "back", "now", "still", "over", "up")
            or t[i + 1] in _LINKERS and t[i + 1] not in ("that", "which", "right", "just"))

    def _direction_words(self, end: int) -> int | None:
        """Start of a direction adjective (with its suffixes) ending at ``end`` and standing
        after a determiner ("the left hand", "the top"), else None."""
        j = end
        while j > 0 and self.t[j - 1] in DIRECTION_SUFFIXES:
            j -= 1
        if j > 1 and self.t[j - 1] in DIRECTION_ADJECTIVES and self.t[j - 2] in DETERMINERS:
            return j - 1
        return None

    def _directed(self, m: Mention) -> Mention:
        """``m`` widened to a direction adjective before it that picks one of its objects out
        ("the left drill" of two drills, "the top camera"), else ``m``."""
        if m.kind != "object" or len(m.ids) < 2:
            return m
        start = self._direction_words(m.start)
        if start is None:
            return m
        picked = extreme(self.world, m.ids, DIRECTION_ADJECTIVES[self.t[start]])
        return m if picked is None else Mention(start, m.end, frozenset({picked}), m.kind)

    def _placeholders(self, chunks: dict[int, tuple[int, Phrase, Mention]]) -> None:
        """Add an NP for each placeholder noun with its determiner ("the thing", "the left
        one", "whatever"), grounded to what it may stand for: the objects of the nearest object
        mention before it ("the drill ... the left one"), else every object that is neither a
        module nor the robot. Right after an object mention, "the one" is no NP of its own: it
        opens that mention's modifier ("the wrench, the one in i-hab", see :meth:`_modifier`)."""
        t, world = self.t, self.world
        taken = {i for st, (e, _n, _m) in chunks.items() for i in range(st, e)}
        portable = frozenset(o.id for o in world.objects if not o.is_capsule and o.id != world.robot)
        for i, w in enumerate(t):
            if i in taken or w not in BARE_PLACEHOLDERS | PLACEHOLDER_NOUNS:
                continue
            direction = self._direction_words(i) if w in PLACEHOLDER_NOUNS else None
            if w in BARE_PLACEHOLDERS:
                start = i
            elif direction is not None:
                start = direction - 1                 # "the left one", "the top one"
            else:
                start = i - 1 if i > 0 and (pos_of(t[i - 1]) == "JJ" or t[i - 1] == "other") else i
                if start == 0 or t[start - 1] not in DETERMINERS:
                    continue                          # "one more thing": no determiner, no object
                start -= 1                            # "the other one", "the small thing"
            if any(k in taken for k in range(start, i)):
                continue
            if direction is None and any(e == start and m.kind == "object" for e, _n, m in chunks.values()):
                continue      # "the wrench, the one in i-hab": the modifier's, see _modifier
            before = [m for st, (e, _n, m) in chunks.items() if e <= start and m.kind == "object"]
            ids = max(before, key=lambda m: m.end).ids if before else portable
            if direction is not None:
                picked = extreme(world, ids, DIRECTION_ADJECTIVES[t[direction]])
                ids = frozenset({picked}) if picked else ids
            if not ids:
                continue
            kids = [Word("DT" if k < i and t[k] in DETERMINERS else "JJ" if k < i else "NN", t[k])
                    for k in range(start, i + 1)]
            chunks[start] = (i + 1, _P("NP", _objects(ids), *kids), Mention(start, i + 1, ids, "placeholder"))
            taken |= set(range(start, i + 1))

    def _modifier(self, end: int, nxt_item: tuple[int, int, Phrase, frozenset[str], str],
                  relative: bool = False) -> tuple[Phrase, str, str, int] | None:
        """A spatial PP between an object NP ending at ``end`` and the next NP ``nxt_item``
        (``relative``: a copula after it still describes, "whatever is in the bag")."""
        t = self.t
        nxt, lm_end, lm_node, lm_ids, lm_kind = nxt_item
        j = end
        linkers: list[str] = []
        if j + 1 < nxt and t[j] in DETERMINERS and t[j + 1] in PLACEHOLDER_NOUNS:
            linkers += t[j:j + 2]      # an apposition: "the drill, the one on the left of the laptop"
            j += 2
        while j < nxt and t[j] in _LINKERS:
            linkers.append(t[j])
            j += 1
        if (linkers and linkers[0] in _COPULAS or self._contracted_is(end - 1)) and not relative:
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
                    relative = linkers[0] in ("that", "which", "that's", "thats") or (
                        len(linkers) > 1 and linkers[1] in PLACEHOLDER_NOUNS)
                    pp = _P("SBAR" if relative else "VP", [g],
                            *[Word("NN" if w in PLACEHOLDER_NOUNS else pos_of(w), w) for w in linkers], pp)
                return pp, rel, landmark, lm_end
        return None

    def _check(self, pps: dict[int, tuple[int, Phrase, frozenset[str], str]]) -> None:
        """The meaning's arguments must be mentioned, objects picked out exactly, and a task
        phrase's grounding must be a part of the meaning."""
        for m in self.meaning or ():
            self._check_one(m, pps)
        if self.meaning is not None:
            _check_task_phrases(self, pps)

    def _check_one(self, m: Symbol, pps: dict[int, tuple[int, Phrase, frozenset[str], str]]) -> None:
        if m.cls in ("speech_act", "ask_capabilities", "patrol"):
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


# --- task phrases ----------------------------------------------------------------------------
#: Words that open a condition (an SBAR): "whenever the crew calls", "once you've been in a".
_SUBORDINATORS: tuple[tuple[str, ...], ...] = (
    ("as", "soon", "as"), ("every", "time"), ("each", "time"), ("any", "time"), ("in", "case"),
    ("whenever",), ("once",), ("if",), ("when",), ("until",), ("till",), ("til",), ("before",),
    ("after",), ("anytime",), ("should",))
#: Who calls, and the words for calling ("whenever the crew calls", "if someone pings you").
_CALLERS = frozenset("crew crewmember crewmembers crewmate crewmates someone somebody anyone anybody "
                     "astronaut astronauts commander i we they member people one".split())
_CALL_WORDS = frozenset("call calls called calling summon summons summoned page pages paged ping "
                        "pings pinged radio radios rings ring shout shouts yell yells asks ask "
                        "needs wants requests request buzzes buzz".split())
#: A hatch found closed ("if the hatch to node 3 is closed").
_HATCH_WORDS = frozenset("hatch hatches door doors hatchway passage way".split())
_CLOSED_WORDS = frozenset("closed shut blocked sealed locked jammed stuck".split())
#: Openers of a condition that bounds a wait ("until you visit b", "before visiting b").
_UNTIL_WORDS = frozenset("until till til before".split())
#: Openers of a hatch or call condition that never open a visit condition.
_HATCH_ONLY_OPENERS = frozenset("if should in".split())
#: Words between a condition's opener and the capsule it is about ("once you have visited").
_VISIT_GAP = frozenset(
    "you you've youve you're youre you'll have has had are is get got gotten been visited visit "
    "visiting visits reached reach reaching reach left leave leaving leaves exit exited exiting "
    "exits finished finish done with in at to through the been gone go went come came coming each every "
    "a any your "
    "arrive arrived arriving enter entered entering entering pass passed passing check checked "
    "checking stop stopped stopping by made make it back out of from ever first already "
    "successfully".split())
#: Words between an avoidance opener and the capsule ("without ever passing through").
_AVOID_GAP = frozenset(
    "going passing flying entering crossing transiting using touching visiting stopping cutting "
    "heading moving traveling travelling floating drifting routing going through via into in by at "
    "to the ever once go fly enter pass visit cross transit use touch stop set foot float drift "
    "route head travel again any part of".split())
#: Opener words of avoidance ("avoid the lab", "never enter columbus").
_AVOID_OPENERS = frozenset("without avoid avoiding bypass bypassing dodge dodging "
                           "circumvent circumventing never".split())
#: "skip the cupola" alone cancels a goal; beside a task it avoids ("... skipping the lab").
_TASK_AVOID_OPENERS = frozenset("skip skipping not".split())
_THROUGH_WORDS = frozenset("through via pass passing cross crossing enter entering transit transiting".split())
_STAY_WORDS = frozenset("stay keep steer remain staying keeping".split())
_AWAY_WORDS = frozenset("out away clear well".split())
#: "don't go through the lab" is avoidance only beside another clause of a task.
_NOT_OPENERS = frozenset("don't dont not skip skipping".split())
#: Repetition ("again and again", "in a loop").
_REPEAT_PHRASES: tuple[tuple[str, ...], ...] = (
    ("over", "and", "over", "again"), ("again", "and", "again"), ("over", "and", "over"),
    ("round", "and", "round"), ("back", "and", "forth"), ("in", "a", "loop"), ("on", "a", "loop"),
    ("on", "repeat"), ("on", "loop"), ("nonstop",), ("forever",), ("continuously",), ("continually",),
    ("repeatedly",), ("indefinitely",), ("endlessly",), ("perpetually",), ("constantly",))
#: Words that open the next step of a sequence ("and then", "after that", "followed by").
_STEP_OPENERS: tuple[tuple[str, ...], ...] = (
    ("and", "after", "that"), ("and", "then"), ("after", "that"), ("followed", "by"),
    ("and", "finally"), ("after", "which"), ("and", "afterwards"), ("and", "next"), ("then",),
    ("afterwards",), ("afterward",), ("finally",), ("next",), ("later",), ("subsequently",),
    ("lastly",))

Chunks = dict[int, tuple[int, Phrase, frozenset[str], str]]


class _TaskLayer:
    """Groups the chunks of a task utterance into task phrases, each grounding the part of
    the task it says (the root combines them):

    * ``SBAR`` conditions: ``event(crew_call)`` ("whenever the crew calls"), ``visited(a)``
      ("once you have been in a"), ``until(a)`` ("until you visit a", "before visiting
      a"), ``closed(a)`` ("if the hatch to a is closed", one per capsule named);
    * avoidance (``PP`` "without passing through a", ``VP-AVOID`` "stay out of a", "never
      enter a", and beside another task phrase "don't go through a"): ``avoid(a)``;
    * ``ADVP`` repetition ("again and again", "in a loop"): ``patrol()``;
    * ``VP-STEP`` steps after a sequence word ("and then to b"), nested to the right, each
      grounding ``visit`` of its capsule and of the steps it holds, and ``sequence(b,c)``
      from its capsule to the next step's: the order is in the nesting, so the root's
      ``sequence(a,b)`` reads which child names which capsule.

    Only an utterance with one of these phrases is a task; every other utterance keeps
    its brackets.
    """

    def __init__(self, b: _Builder, pps: Chunks):
        self.b = b
        self.t = b.t
        self.n = b.n
        self.pps = dict(pps)

    # helpers
    def _chunk_at(self, i: int) -> tuple[int, Phrase, frozenset[str], str] | None:
        return self.pps.get(i)

    def _capsule_chunk(self, i: int) -> bool:
        c = self.pps.get(i)
        return c is not None and c[3] == "capsule"

    def _inside_chunk(self, i: int) -> bool:
        return any(s <= i < e for s, (e, *_r) in self.pps.items())

    def _match(self, i: int, seqs: Iterable[tuple[str, ...]]) -> tuple[str, ...] | None:
        for seq in seqs:
            if tuple(self.t[i:i + len(seq)]) == seq and not any(self._inside_chunk(k) for k in range(i, i + len(seq))):
                return seq
        return None

    def _wrap(self, label: str, start: int, end: int, syms: Iterable[Symbol], kind: str = "task") -> None:
        """Make the tokens [start, end) one phrase (the chunks inside become its children)."""
        kids: list[Phrase | Word] = []
        ids: set[str] = set()
        i = start
        while i < end:
            c = self.pps.pop(i, None)
            if c is not None:
                kids.append(c[1])
                ids |= c[2]
                i = c[0]
            else:
                w = self.t[i]
                kids.append(Word(pos_of(w), w))
                i += 1
        self.pps[start] = (end, _P(label, syms, *kids), frozenset(ids), kind)
        self.b.task_phrases += 1

    def _capsule_ids(self, start: int, end: int) -> list[str]:
        return sorted({x for s, (e, _n, ids, k) in self.pps.items() if start <= s and e <= end
                       and k == "capsule" for x in ids})

    # the phrases
    def build(self) -> Chunks:
        self._conditions()
        self._avoidance(task_context=False)
        self._repetition()
        self._steps()
        if self.b.task_phrases:
            self._avoidance(task_context=True)
        return self.pps

    def _conditions(self) -> None:
        t, i = self.t, 0
        while i < self.n:
            opener = None if self._inside_chunk(i) else self._match(i, _SUBORDINATORS)
            if opener is None or tuple(t[i:i + 2]) in (("after", "that"), ("after", "which")):
                i += 1
                continue
            j = i + len(opener)
            span = self._crew_call(j) or self._hatch(j) or self._visited(j)
            if span is None:
                i += 1
                continue
            end, syms = span
            if syms[0].cls in ("visited", "until") and opener[0] in _HATCH_ONLY_OPENERS:
                i += 1      # "if you had to go to the cupola, which way" asks, it sets no condition
                continue
            self._wrap("SBAR", i, end, syms)
            i = end

    def _crew_call(self, j: int) -> tuple[int, list[Symbol]] | None:
        t = self.t
        for k in range(j, min(self.n, j + 6)):
            if self._capsule_chunk(k):
                return None
            if t[k] in _CALL_WORDS and any(w in _CALLERS for w in t[j:k]):
                end = k + 1
                while end < self.n and t[end] in ("you", "for", "help", "out", "on", "the", "radio", "me") \
                        and not self._capsule_chunk(end) and self.pps.get(end, (0, 0, 0, ""))[3] != "capsule":
                    c = self.pps.get(end)
                    end = c[0] if c is not None else end + 1
                return end, [_sym("event", "crew_call")]
        return None

    def _hatch(self, j: int) -> tuple[int, list[Symbol]] | None:
        t = self.t
        window = range(j, min(self.n, j + 12))
        if not any(t[k] in _HATCH_WORDS for k in window if not self._inside_chunk(k)):
            return None
        for k in window:
            if t[k] in _CLOSED_WORDS and not self._inside_chunk(k):
                caps = self._capsule_ids(j, k)
                if not caps or any(s < k < e for s, (e, *_r) in self.pps.items()):
                    return None
                return k + 1, [_sym("closed", c) for c in caps]
        return None

    def _visited(self, j: int) -> tuple[int, list[Symbol]] | None:
        k = j
        while k < self.n and k - j < 6:
            c = self._chunk_at(k)
            if c is not None and c[3] == "robot":      # "once you have been in the jem"
                k = c[0]
            elif c is None and self.t[k] in _VISIT_GAP:
                k += 1
            else:
                break
        c = self._chunk_at(k)
        if c is None or c[3] != "capsule" or (k == j and self.t[j - 1] not in _UNTIL_WORDS):
            return None      # "after columbus" alone is an order, not a condition
        # "until you visit b" / "before visiting b" bound a wait; "once you have been in a" starts one
        cls = "until" if self.t[self._opener_start(j)] in _UNTIL_WORDS else "visited"
        return c[0], [_sym(cls, x) for x in sorted(c[2])]

    def _opener_start(self, j: int) -> int:
        """The first word of the condition opener that ends just before ``j``."""
        for seq in _SUBORDINATORS:
            if j - len(seq) >= 0 and tuple(self.t[j - len(seq):j]) == seq:
                return j - len(seq)
        return j - 1

    def _avoidance(self, task_context: bool) -> None:
        t, i = self.t, 0
        while i < self.n:
            if self._inside_chunk(i) and i not in self.pps or self.pps.get(i, (0, 0, 0, ""))[3] == "task":
                i = self.pps[i][0] if i in self.pps else i + 1
                continue
            w = t[i]
            j = None
            if (w in _AVOID_OPENERS and not (w == "never" and i + 1 < self.n and t[i + 1] == "mind")) \
                    or (w in _STAY_WORDS and i + 1 < self.n
                        and (t[i + 1] in _AWAY_WORDS or self._chunk_starts_with(i + 1, _AWAY_WORDS))):
                j = i + 1
            elif (w in _NOT_OPENERS or (w == "do" and i + 1 < self.n and t[i + 1] == "not")) \
                    and (task_context or (i > 0 and self._passes_through(i + (2 if w == "do" else 1)))):
                # "don't go to columbus" is a negated command; "go to node 3, but don't pass
                # through the lab" avoids the lab on the way
                j = i + (2 if w == "do" else 1)
            if j is None:
                i += 1
                continue
            k = j
            while k < self.n and not self._chunk_at(k) and (t[k] in _AVOID_GAP or t[k] in _AWAY_WORDS) and k - j < 5:
                k += 1
            c = self._chunk_at(k)
            if c is None or c[3] != "capsule":
                i += 1
                continue
            # its own label: a root "do not go to columbus" (negated) must not look like the
            # phrase "do not go through columbus" inside a task
            label = "PP" if pos_of(w) == "IN" else "VP-AVOID"
            self._wrap(label, i, c[0], [_sym("avoid", x) for x in sorted(c[2])])
            i = c[0]

    def _passes_through(self, j: int) -> bool:
        """Whether the words from ``j`` to the next chunk speak of passing through it."""
        k = j
        while k < self.n and k - j < 5:
            if self.t[k] in _THROUGH_WORDS:     # the words, or the preposition of a PP chunk
                return True
            if self._chunk_at(k):
                return False
            k += 1
        return False

    def _chunk_starts_with(self, i: int, words: frozenset[str]) -> bool:
        c = self._chunk_at(i)
        return c is not None and c[3] == "capsule" and self.t[i] in words

    def _repetition(self) -> None:
        i = 0
        while i < self.n:
            seq = None if self._inside_chunk(i) else self._match(i, _REPEAT_PHRASES)
            if seq is None:
                i += 1
                continue
            self._wrap("ADVP", i, i + len(seq), [_sym("patrol")])
            i += len(seq)

    def _steps(self) -> None:
        """Right-nested steps after sequence words, built right to left."""
        t = self.t
        openers: list[tuple[int, int]] = []
        i = 0
        while i < self.n:
            seq = None if self._inside_chunk(i) else self._match(i, _STEP_OPENERS)
            if seq is not None and seq[-1] == "next" and i + len(seq) < self.n \
                    and t[i + len(seq)] in ("to", "door"):
                seq = None      # "next to node 2" is a place
            if seq is not None:
                openers.append((i, i + len(seq)))
                i += len(seq)
            else:
                i += 1
        if not openers:
            return
        stops = sorted(s for s, c in self.pps.items() if c[3] == "task")
        nested: tuple[int, list[str], Phrase] | None = None   # the step to the right
        for n_op, (start, after) in reversed(list(enumerate(openers))):
            # a step needs a capsule before its opener (the step it follows)
            if not any(c[3] == "capsule" and e <= start for s, (e, *_r, ) in self.pps.items()
                       for c in [self.pps[s]]) and not any(
                           c[3] == "task" and e <= start for s, c in self.pps.items() for e in [c[0]]):
                nested = None
                continue
            limit = openers[n_op + 1][0] if n_op + 1 < len(openers) else self.n
            limit = min([limit] + [s for s in stops if s >= after])
            caps = [(s, c) for s, c in self.pps.items() if after <= s and c[0] <= limit and c[3] == "capsule"]
            if len(caps) != 1 or len(caps[0][1][2]) != 1:
                nested = None
                continue
            (cap_start, cap), = caps
            end = cap[0]
            # take the words up to the next step when it follows directly
            follow = nested if nested is not None and nested[0] == limit else None
            if follow is not None:
                end = limit + 0
                end = self.pps[follow[0]][0]
            (cid,) = tuple(cap[2])
            syms = [_sym("visit", cid)]
            if follow is not None:
                inner = self.pps[follow[0]][1]
                syms += list(inner.groundings or ())
                syms.append(_sym("sequence", cid, follow[1][0]))
            else:
                end = max(end, limit) if all(not self._chunk_at(k) and t[k] in _STEP_TRAILERS
                                             for k in range(cap[0], limit)) else end
            self._wrap("VP-STEP", start, end, syms)
            nested = (start, [cid], self.pps[start][1])


#: Words after a step's capsule that stay in the step ("then columbus please").
_STEP_TRAILERS = frozenset("please pls plz too also as well afterwards next after that".split())


def _check_task_phrases(b: _Builder, pps: Chunks) -> None:
    """A task phrase must say a part of the meaning: its avoid(a) must be avoided, its
    visit(a) visited, its condition used by a clause (no "without the lab" for a task that
    goes through the lab)."""
    meaning = set(b.meaning or ())
    used: set[Symbol] = set()
    for m in meaning:
        a = [str(x) for x in m.args]
        if m.cls == "avoid":
            used.add(_sym("avoid", a[0]))
        elif m.cls == "avoid_until":
            used |= {_sym("avoid", a[0]), _sym("until", a[1])}
        elif m.cls == "avoid_after":
            used |= {_sym("visited", a[0]), _sym("avoid", a[1])}
        elif m.cls in ("visit", "sequence", "patrol"):
            used.add(m)
            if m.cls == "sequence":
                used |= {_sym("visit", a[0]), _sym("visit", a[1])}
        elif m.cls == "on_event":
            used.add(_sym("event", a[0]))
        elif m.cls == "on_hatch_closed":
            used |= {_sym("closed", a[0]), _sym("closed", a[1])}
        elif m.cls in ("on_visit", "on_visit_next"):
            used.add(_sym("visited", a[0]))
        elif m.cls == "action" and a[0] == "navigate":
            used.add(_sym("visit", a[1]))
    meaning_is_task = any(m.kind in ("task",) for m in meaning)
    for _s, (_e, node, _ids, kind) in pps.items():
        if kind != "task":
            continue
        for p in node.postorder():
            if p.groundings is None or not any(g.kind in ("task", "task_part") for g in p.groundings):
                continue
            if not meaning_is_task:
                continue     # talk or unsupported that merely sounds like a task: the root says so
            for g in p.groundings:
                if g.cls == "closed":
                    if not any(m.cls == "on_hatch_closed" and str(g.args[0]) in map(str, m.args[:2])
                               for m in meaning):
                        raise AnnotationError(f"{' '.join(b.t)!r}: {p.label} phrase {g} is no part of the meaning")
                elif g not in used:
                    raise AnnotationError(f"{' '.join(b.t)!r}: {p.label} phrase {g} is no part of the meaning "
                                          f"{' '.join(m.text for m in sorted(meaning))}")


def chunk_parse(utterance: str, world: World) -> Phrase:
    """The phrase tree of ``utterance`` in ``world``, without groundings.

    The fragment's bracketing where it covers the utterance, else the chunks.
    Never raises for non-empty text (an empty utterance is an AnnotationError).
    (One phrase per sentence was tried and measured worse on free_dev and the
    written dev examples: 0.778 vs 0.844 of commands right.)
    """
    return _bracket(utterance, world, None, grounded=False).strip()


def annotate_meaning(utterance: str, world: World, meaning: Symbol | Sequence[Symbol] | None) -> Phrase:
    """The grounded tree of ``utterance`` whose root means ``meaning`` (None or (): not
    understood; several symbols: a task's clauses, :func:`dcg.meanings.meaning_symbols`).

    Raises :class:`~dcg.fragment.AnnotationError` when a mention the
    meaning needs is missing or does not pick out exactly its object, or a task
    phrase ("without passing through the lab") says what the meaning does not.
    """
    root = () if meaning is None else (meaning,) if isinstance(meaning, Symbol) else tuple(sorted(set(meaning)))
    return _bracket(utterance, world, root, grounded=True)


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


def _bracket(utterance: str, world: World, meaning: tuple[Symbol, ...] | None, grounded: bool) -> Phrase:
    """One bracketing for parsing (``grounded=False``) and annotation: the same brackets."""
    tokens = tokenize(utterance)
    if not tokens:
        raise AnnotationError("empty utterance")
    # a task ("go to harmony and then columbus") always gets its task phrases, which the
    # fragment's bracketer knows nothing of
    probe = _Builder(tokens, world, None, _asks(utterance))
    tree = probe.build()
    if probe.task_phrases:
        if not grounded:
            return tree
        return _Builder(tokens, world, meaning, _asks(utterance)).build()
    frag = _fragment_tree(utterance, world)
    if frag is not None:
        # parsing uses the fragment's brackets whenever they cover the text, so annotation
        # does too; only the root's grounding comes from the writer's meaning
        if not grounded or frag.groundings == meaning:
            return frag
        return replace(frag, groundings=meaning)
    if not grounded:
        return tree
    return _Builder(tokens, world, meaning, _asks(utterance)).build()
