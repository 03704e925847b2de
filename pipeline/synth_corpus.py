"""The corpus's annotation conventions as code, and a seeded synthetic corpus generator.

Two parts:

* :func:`annotate` turns an utterance of the corpus's controlled fragment of
  English and a world into a grounded phrase tree that follows the annotation
  conventions of ``data/corpus/README.md`` (and reproduces the paper's 14
  examples exactly). The hand-checked corpus's authoring scripts
  (``data/corpus/authoring/``) use it to bracket and ground utterances whose
  meaning was written down separately, and check that the root grounding
  equals that meaning. Spatial groundings are computed from the world's
  geometry (:func:`relation_holds`), so they are true by construction.

* :func:`generate` builds random stations (``n_capsules`` capsules joined by a
  random tree of hatches, ``n_objects`` objects placed in them, some with
  spatial twins, containers holding objects, some facts left unknown) and
  random utterances of every kind in the corpus (navigation, pick-up with
  spatial disambiguation, connection and location declarations, noun
  phrases), annotates them with :func:`annotate` and returns
  :class:`dcg.corpus.Example` objects with inline worlds. It is deterministic
  for a seed. :func:`write` / :func:`main_synth` write JSONL (``dcg corpus
  synth``). Synthetic data is for scale only; it is never mixed into the
  hand-checked splits.
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np

from dcg.corpus import Example, write_split
from dcg.errors import DCGError
from dcg.space import CONTAINER_TYPES
from dcg.symbols import Symbol
from dcg.text import tokenize
from dcg.tree import Phrase, Word
from dcg.world import World, world_from_dict

__all__ = [
    "AnnotationError", "annotate", "relation_holds", "generate", "write", "main_synth",
    "NAV_VERBS", "PICK_VERBS", "NEAR_DISTANCE", "DIRECTIONAL_MIN", "DOMINANCE",
    "DIRECTIONAL_MAX_DISTANCE",
]


class AnnotationError(DCGError):
    """An utterance outside the controlled fragment, or one that does not ground uniquely."""


# --- geometry ---------------------------------------------------------------------------
#: "near" / "next to" / "beside": centres at most this far apart (metres).
NEAR_DISTANCE = 1.0
#: left/right/front/back/above/below: the offset along the relation's axis must be at
#: least DIRECTIONAL_MIN, at least DOMINANCE times each of the other two components
#: (a diagonal neighbour is neither), and the objects at most DIRECTIONAL_MAX_DISTANCE
#: apart ("to the left of the laptop" means close by).
DIRECTIONAL_MIN = 0.15
DOMINANCE = 1.5
DIRECTIONAL_MAX_DISTANCE = 2.5
#: relation -> (axis in the world's (front, left, up) frame, sign)
_DIRECTIONS = {"front": (0, 1), "back": (0, -1), "left": (1, 1), "right": (1, -1),
               "above": (2, 1), "below": (2, -1)}


def _frame_positions(world: World) -> dict[str, np.ndarray]:
    cache = getattr(world, "_synth_positions", None)
    if cache is None:
        pos, known = world.positions()
        cache = {o.id: pos[i] for i, o in enumerate(world.objects) if known[i]}
        object.__setattr__(world, "_synth_positions", cache)
    return cache


def _is_within(world: World, obj: str, place: str) -> bool:
    """Whether ``obj`` is (transitively) inside ``place`` according to the world's ``in`` facts."""
    cur = world[obj].inside
    seen = set()
    while cur is not None and cur not in seen:
        if cur == place:
            return True
        seen.add(cur)
        cur = world[cur].inside
    return False


def relation_holds(world: World, relation: str, obj: str, landmark: str) -> bool:
    """Whether ``obj`` stands in ``relation`` to ``landmark`` in ``world``.

    ``inside``: the world's containment (``in``, followed through containers);
    ``near``: centres within :data:`NEAR_DISTANCE`; directions: the offset, in
    the world's (front, left, up) frame, points mostly along the relation's
    axis (see :data:`DIRECTIONAL_MIN`, :data:`DIRECTIONAL_MAX_DISTANCE`);
    ``connected``: a hatch joins the two capsules. Unknown positions make
    spatial relations false.
    """
    if obj == landmark:
        return False
    if relation == "inside":
        return _is_within(world, obj, landmark)
    if relation == "connected":
        return world.is_connected(obj, landmark)
    pos = _frame_positions(world)
    if obj not in pos or landmark not in pos:
        return False
    d = pos[obj] - pos[landmark]
    dist = float(np.linalg.norm(d))
    if relation == "near":
        return dist <= NEAR_DISTANCE
    axis, sign = _DIRECTIONS[relation]
    comp = sign * d[axis]
    other = max(abs(d[k]) for k in range(3) if k != axis)
    return bool(comp >= DIRECTIONAL_MIN and comp >= DOMINANCE * other
                and dist <= DIRECTIONAL_MAX_DISTANCE)


# --- lexicon ----------------------------------------------------------------------------
NUM_WORDS = frozenset("0 1 2 3 4 5 6 7 8 9 10 11 12 one two three four five six seven eight "
                      "nine ten eleven twelve".split())
#: Words of multi-word names tagged JJ (everything else in a name is NN, numbers CD).
ADJ_WORDS = frozenset("japanese european american russian permanent multipurpose functional "
                      "mini joint pressurized universal small large main central international expandable".split())
#: Verbs of navigation (followed by "to"/"into" + a capsule); "enter" takes the capsule directly.
NAV_VERBS = ("go", "fly", "move", "navigate", "head", "travel", "return", "proceed", "float")
NAV_DIRECT_VERBS = ("enter",)
#: Particles after a navigation verb: "head over to", "go back to".
NAV_PARTICLES = {"over": "RP", "back": "RB"}
#: Verbs of picking up; "pick" needs the particle "up" (before or after the object).
PICK_VERBS = ("get", "grab", "fetch", "retrieve", "take", "pick", "collect", "bring")
MODALS = ("can", "could", "would", "will")
CAPSULE_SUFFIXES = ("capsule", "module")
#: Participles of connection declarations: "X is connected/attached/joined/linked to Y".
CONN_VBN = ("connected", "attached", "joined", "linked")
#: Finite verbs of connection declarations: "X connects to Y", "X leads to Y".
CONN_VBZ = ("connects", "leads", "attaches")
#: Participles of location declarations: "X is located/stored/kept in Y".
LOC_VBN = ("located", "stored", "kept")
#: Single-word prepositions that carry their relation: (word, relation).
SIMPLE_SPATIAL = {"behind": "back", "above": "above", "below": "below", "under": "below",
                  "beneath": "below", "underneath": "below", "near": "near", "beside": "near",
                  "in": "inside", "inside": "inside", "within": "inside"}
#: "next to" / "close to": (JJ next) (PP to NP).
NEAR_ADJ = ("next", "close")


def _sym(cls: str, *args: str) -> Symbol:
    return Symbol.make(cls, *args)


def _P(label: str, syms: Iterable[Symbol], *kids) -> Phrase:
    return Phrase(label, tuple(kids), tuple(sorted(set(syms))))


def _name_pos(tok: str) -> str:
    if tok in NUM_WORDS:
        return "CD"
    if tok in ADJ_WORDS:
        return "JJ"
    return "NN"


class _Lexicon:
    def __init__(self, world: World):
        self.world = world
        self.caps: dict[tuple[str, ...], str] = {}
        self.objs: dict[tuple[str, ...], set[str]] = {}
        for o in world.objects:
            if o.is_capsule:
                for n in o.all_names():
                    self.caps[tuple(n.split())] = o.id
            else:
                names = set(o.names) | {o.type.replace("_", " ")}
                for n in names:
                    self.objs.setdefault(tuple(n.split()), set()).add(o.id)
        self.maxlen = max([len(k) for k in list(self.caps) + list(self.objs)] + [1])
        self.robot = world.robot
        self.robot_names = set(world[world.robot].all_names()) if world.robot else set()


def _lexicon(world: World) -> _Lexicon:
    lex = getattr(world, "_synth_lexicon", None)
    if lex is None:
        lex = _Lexicon(world)
        object.__setattr__(world, "_synth_lexicon", lex)
    return lex


class _Fail(Exception):
    pass


@dataclass
class _NP:
    node: Phrase
    ids: frozenset[str]
    kind: str          # "capsule" or "object"
    end: int


class _Parser:
    def __init__(self, tokens: list[str], world: World):
        self.t = tokens
        self.n = len(tokens)
        self.w = world
        self.lex = _lexicon(world)

    def tok(self, i: int) -> str | None:
        return self.t[i] if 0 <= i < self.n else None

    def expect(self, i: int, *words: str) -> int:
        if self.tok(i) not in words:
            raise _Fail(f"expected {'/'.join(words)!r} at word {i + 1}, found {self.tok(i)!r}")
        return i + 1

    # --- noun phrases --------------------------------------------------------------
    def np_base(self, i: int, kind: str | None = None) -> _NP:
        """(NP [DT the] NAME... [NN capsule|module]) naming capsules or objects."""
        kids: list[Any] = []
        j = i
        if self.tok(j) == "the":
            kids.append(Word("DT", "the"))
            j += 1
        for k in range(min(self.lex.maxlen, self.n - j), 0, -1):
            key = tuple(self.t[j:j + k])
            if kind != "object" and key in self.lex.caps:
                cid = self.lex.caps[key]
                kids += [Word(_name_pos(x), x) for x in key]
                j += k
                if self.tok(j) in CAPSULE_SUFFIXES:
                    kids.append(Word("NN", self.t[j]))
                    j += 1
                ids = frozenset({cid})
                return _NP(_P("NP", [_sym("object", cid)], *kids), ids, "capsule", j)
            if kind != "capsule" and key in self.lex.objs:
                ids = frozenset(self.lex.objs[key])
                kids += [Word(_name_pos(x), x) for x in key]
                j += k
                return _NP(_P("NP", [_sym("object", x) for x in ids], *kids), ids, "object", j)
        raise _Fail(f"no {kind or 'object or capsule'} name at word {i + 1} ({' '.join(self.t[i:i + 3])!r})")

    def landmark(self, i: int) -> tuple[_NP, str]:
        np_ = self.np_base(i)
        if len(np_.ids) != 1:
            raise _Fail(f"landmark {' '.join(self.t[i:np_.end])!r} names {len(np_.ids)} objects; "
                        "a landmark must be unique")
        return np_, next(iter(np_.ids))

    def spatial_pp(self, i: int) -> tuple[Phrase, str, str, int]:
        """A spatial modifier: (PP {region(rel,L)} ...); returns (node, rel, L, end)."""
        w = self.tok(i)
        if w in ("to", "on") and self.tok(i + 1) == "the" and self.tok(i + 2) in ("left", "right") \
                and self.tok(i + 3) == "of":
            rel = self.t[i + 2]
            lm, lid = self.landmark(i + 4)
            reg = _sym("region", rel, lid)
            node = _P("PP", [reg], Word("TO" if w == "to" else "IN", w),
                      _P("NP", [reg],
                         _P("NP", [_sym("spatial_relation", rel)], Word("DT", "the"), Word("NN", rel)),
                         _P("PP", [_sym("object", lid)], Word("IN", "of"), lm.node)))
            return node, rel, lid, lm.end
        if w == "in" and self.tok(i + 1) == "front" and self.tok(i + 2) == "of":
            lm, lid = self.landmark(i + 3)
            reg = _sym("region", "front", lid)
            node = _P("PP", [reg], Word("IN", "in"),
                      _P("NP", [reg],
                         _P("NP", [_sym("spatial_relation", "front")], Word("NN", "front")),
                         _P("PP", [_sym("object", lid)], Word("IN", "of"), lm.node)))
            return node, "front", lid, lm.end
        if w in NEAR_ADJ and self.tok(i + 1) == "to":
            lm, lid = self.landmark(i + 2)
            reg = _sym("region", "near", lid)
            node = _P("PP", [reg], Word("JJ", w),
                      _P("PP", [_sym("object", lid)], Word("TO", "to"), lm.node))
            return node, "near", lid, lm.end
        if w in SIMPLE_SPATIAL:
            rel = SIMPLE_SPATIAL[w]
            lm, lid = self.landmark(i + 1)
            reg = _sym("region", rel, lid)
            return _P("PP", [reg], Word("IN", w), lm.node), rel, lid, lm.end
        raise _Fail(f"no spatial phrase at word {i + 1}")

    def modifier(self, i: int) -> tuple[Phrase, str, str, int]:
        """PP | (SBAR (WDT that|which) (VP (VBZ is) PP)) | (VP (VBN located) PP)."""
        w = self.tok(i)
        if w in ("that", "which") and self.tok(i + 1) == "is":
            pp, rel, lid, end = self.spatial_pp(i + 2)
            reg = pp.groundings
            node = _P("SBAR", reg, Word("WDT", w), _P("VP", reg, Word("VBZ", "is"), pp))
            return node, rel, lid, end
        if w in LOC_VBN:
            pp, rel, lid, end = self.spatial_pp(i + 1)
            return _P("VP", pp.groundings, Word("VBN", w), pp), rel, lid, end
        return self.spatial_pp(i)

    def np_full(self, i: int, kind: str | None = "object") -> _NP:
        """An object NP, optionally modified: (NP {selected} (NP {all of the type}) MOD)."""
        head = self.np_base(i, kind)
        if head.end >= self.n or head.kind != "object":
            return head
        try:
            mod, rel, lid, end = self.modifier(head.end)
        except _Fail:
            return head
        sel = frozenset(o for o in head.ids if relation_holds(self.w, rel, o, lid))
        if not sel:
            raise _Fail(f"no object of {' '.join(self.t[i:head.end])!r} is {rel} {lid!r} in world "
                        f"{self.w.name!r}")
        node = _P("NP", [_sym("object", x) for x in sel], head.node, mod)
        return _NP(node, sel, "object", end)

    # --- commands --------------------------------------------------------------------
    def vp_command(self, i: int) -> Phrase:
        kids: list[Any] = []
        j = i
        if self.tok(j) == "please":
            kids.append(Word("UH", "please"))
            j += 1
        v = self.tok(j)
        if v in NAV_VERBS or v in NAV_DIRECT_VERBS:
            kids.append(Word("VB", v))
            j += 1
            if v in NAV_DIRECT_VERBS:
                goal = self.np_base(j, "capsule")
                kids.append(goal.node)
            else:
                if self.tok(j) in NAV_PARTICLES:
                    kids.append(Word(NAV_PARTICLES[self.t[j]], self.t[j]))
                    j += 1
                p = self.expect(j, "to", "into")
                goal = self.np_base(p, "capsule")
                kids.append(_P("PP", goal.node.groundings, Word("TO" if self.t[j] == "to" else "IN", self.t[j]),
                               goal.node))
            j = goal.end
            act = _sym("action", "navigate", next(iter(goal.ids)))
        elif v in PICK_VERBS:
            kids.append(Word("VB", v))
            j += 1
            up_before = v == "pick" and self.tok(j) == "up"
            if up_before:
                kids.append(Word("RP", "up"))
                j += 1
            obj = self.np_full(j, "object")
            kids.append(obj.node)
            j = obj.end
            if v == "pick" and not up_before:
                j = self.expect(j, "up")
                kids.append(Word("RP", "up"))
            if len(obj.ids) != 1:
                raise _Fail(f"{' '.join(self.t[i:j])!r}: the object is ambiguous "
                            f"({', '.join(sorted(obj.ids))}); add a spatial phrase")
            oid = next(iter(obj.ids))
            if not self.w[oid].can_be_picked:
                raise _Fail(f"{oid!r} cannot be picked up")
            act = _sym("action", "pickup", oid)
        else:
            raise _Fail(f"no command verb at word {j + 1} ({v!r})")
        if self.tok(j) == "please":
            kids.append(Word("UH", "please"))
            j += 1
        if j != self.n:
            raise _Fail(f"unexpected words after the command: {' '.join(self.t[j:])!r}")
        return _P("VP", [act], *kids)

    def question(self, i: int) -> Phrase:
        m = self.expect(i, *MODALS)
        self.expect(m, "you")
        if self.lex.robot is None:
            raise _Fail("the world has no robot to address")
        vp = self.vp_command(m + 1)
        you = _P("NP", [_sym("object", self.lex.robot)], Word("PRP", "you"))
        return _P("SQ", vp.groundings, Word("MD", self.t[i]), you, vp)

    def command(self, i: int) -> Phrase:
        if self.tok(i) in MODALS:
            return self.question(i)
        return self.vp_command(i)

    # --- declarations ----------------------------------------------------------------
    def declaration(self) -> Phrase:
        t = self.t
        if t[:5] == ["there", "is", "a", "hatch", "between"]:
            a = self.np_base(5, "capsule")
            self.expect(a.end, "and")
            b = self.np_base(a.end + 1, "capsule")
            if b.end != self.n:
                raise _Fail("unexpected words after the declaration")
            (ia,), (ib,) = a.ids, b.ids
            if ia == ib:
                raise _Fail("a capsule cannot be connected to itself")
            con = _sym("connected", ia, ib)
            pair = [_sym("object", ia), _sym("object", ib)]
            return _P("S", [con], _P("NP", [], Word("EX", "there")),
                      _P("VP", [con], Word("VBZ", "is"),
                         _P("NP", [con],
                            _P("NP", [_sym("spatial_relation", "connected")], Word("DT", "a"), Word("NN", "hatch")),
                            _P("PP", pair, Word("IN", "between"),
                               _P("NP", pair, a.node, Word("CC", "and"), b.node)))))
        subj = self.np_base(0)
        j = subj.end
        w = self.tok(j)
        if subj.kind == "capsule":
            (ia,) = subj.ids
            if w == "and":
                b = self.np_base(j + 1, "capsule")
                k = self.expect(b.end, "are")
                self.expect(k, *CONN_VBN)
                if k + 1 != self.n:
                    raise _Fail("unexpected words after the declaration")
                (ib,) = b.ids
                if ia == ib:
                    raise _Fail("a capsule cannot be connected to itself")
                pair = [_sym("object", ia), _sym("object", ib)]
                return _P("S", [_sym("connected", ia, ib)],
                          _P("NP", pair, subj.node, Word("CC", "and"), b.node),
                          _P("VP", [_sym("spatial_relation", "connected")], Word("VBP", "are"),
                             Word("VBN", t[k])))
            if w == "is" and self.tok(j + 1) in CONN_VBN:
                p = self.expect(j + 2, "to", "with")
                b = self.np_base(p, "capsule")
                (ib,) = b.ids
                inner = self._conn_pp(j + 2, b)
                reg = [_sym("region", "connected", ib)]
                vp = _P("VP", reg, Word("VBZ", "is"), _P("VP", reg, Word("VBN", t[j + 1]), inner))
            elif w in CONN_VBZ:
                p = self.expect(j + 1, "to", "with")
                b = self.np_base(p, "capsule")
                (ib,) = b.ids
                inner = self._conn_pp(j + 1, b)
                vp = _P("VP", [_sym("region", "connected", ib)], Word("VBZ", w), inner)
            else:
                raise _Fail("not a connection declaration")
            if b.end != self.n:
                raise _Fail("unexpected words after the declaration")
            if ia == ib:
                raise _Fail("a capsule cannot be connected to itself")
            return _P("S", [_sym("connected", ia, ib)], subj.node, vp)
        # location: NP is [located|stored|kept] in|inside NP ; NP can be found in NP
        if len(subj.ids) != 1:
            raise _Fail(f"the subject {' '.join(t[:j])!r} names {len(subj.ids)} objects")
        (oid,) = subj.ids
        if oid == self.lex.robot:
            raise _Fail("location declarations about the robot are not in the symbol space")
        if w == "is" and self.tok(j + 1) in LOC_VBN:
            pp, place, end = self._loc_pp(j + 2)
            reg = pp.groundings
            vp = _P("VP", reg, Word("VBZ", "is"), _P("VP", reg, Word("VBN", t[j + 1]), pp))
        elif w == "is":
            pp, place, end = self._loc_pp(j + 1)
            vp = _P("VP", pp.groundings, Word("VBZ", "is"), pp)
        elif t[j:j + 3] == ["can", "be", "found"]:
            pp, place, end = self._loc_pp(j + 3)
            reg = pp.groundings
            vp = _P("VP", reg, Word("MD", "can"),
                    _P("VP", reg, Word("VB", "be"), _P("VP", reg, Word("VBN", "found"), pp)))
        else:
            raise _Fail("not a declaration")
        if end != self.n:
            raise _Fail("unexpected words after the declaration")
        return _P("S", [_sym("located", oid, place)], subj.node, vp)

    def _conn_pp(self, i: int, b: _NP) -> Phrase:
        w = self.t[i]
        return _P("PP", b.node.groundings, Word("TO" if w == "to" else "IN", w), b.node)

    def _loc_pp(self, i: int) -> tuple[Phrase, str, int]:
        w = self.expect(i, "in", "inside", "within")
        place_np, pid = self.landmark(i + 1)
        p = self.w[pid]
        if not (p.is_capsule or p.type in CONTAINER_TYPES):
            raise _Fail(f"{pid!r} is neither a capsule nor a container")
        reg = _sym("region", "inside", pid)
        return _P("PP", [reg], Word("IN", self.t[i]), place_np.node), pid, place_np.end

    # --- entry ---------------------------------------------------------------------------
    def parse(self) -> Phrase:
        errors: list[str] = []
        attempts = []
        if self.tok(0) in self.lex.robot_names and self.n > 1:
            attempts.append(self._vocative)
        attempts += [lambda: self.command(0), self.declaration, self._np_root]
        for f in attempts:
            try:
                return f()
            except _Fail as e:
                errors.append(str(e))
        raise AnnotationError(f"cannot annotate {' '.join(self.t)!r} in world {self.w.name!r}: "
                              + "; ".join(dict.fromkeys(errors)))

    def _vocative(self) -> Phrase:
        rest = self.command(1)
        voc = _P("NP", [_sym("object", self.lex.robot)], Word("NN", self.t[0]))
        return _P("S", rest.groundings, voc, rest)

    def _np_root(self) -> Phrase:
        np_ = self.np_full(0, None)
        if np_.end != self.n:
            raise _Fail(f"unexpected words after the noun phrase: {' '.join(self.t[np_.end:])!r}")
        return np_.node


def annotate(utterance: str, world: World) -> Phrase:
    """The grounded phrase tree of ``utterance`` in ``world`` under the corpus conventions.

    Raises :class:`AnnotationError` for an utterance outside the fragment, an
    ambiguous command or landmark, or a spatial phrase that is false in the world.
    """
    tokens = tokenize(utterance)
    if not tokens:
        raise AnnotationError("empty utterance")
    return _Parser(tokens, world).parse()


# --- synthetic stations ---------------------------------------------------------------------
#: (id, names) of capsules the generator draws from. The capsule names and object types
#: of the hand-checked corpus's novel split (data/corpus/worlds/novel_*.yaml) are left
#: out on purpose, so that synthetic data can be added to training without leaking them.
CAPSULE_POOL: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("jem", ("jem", "kibo", "japanese experiment module")),
    ("harmony", ("harmony", "node 2", "node two")),
    ("columbus", ("columbus", "european laboratory", "european lab")),
    ("us_lab", ("us lab", "destiny", "us laboratory", "american laboratory")),
    ("node1", ("unity", "node 1", "node one")),
    ("node3", ("tranquility", "node 3", "node three")),
    ("cupola", ("cupola",)),
    ("node4", ("node 4", "node four")),
    ("nauka", ("nauka", "multipurpose laboratory module")),
    ("pirs", ("pirs", "docking compartment")),
    ("tianhe", ("tianhe", "core module")),
    ("wentian", ("wentian",)),
    ("mengtian", ("mengtian",)),
    ("axiom", ("axiom", "axiom module")),
    ("starlab", ("starlab",)),
    ("haven", ("haven",)),
    ("aurora", ("aurora",)),
    ("orion", ("orion",)),
    ("vega", ("vega",)),
    ("lyra", ("lyra",)),
    ("atlas", ("atlas",)),
    ("hermes", ("hermes",)),
    ("polaris", ("polaris",)),
    ("sirius", ("sirius",)),
)
#: Object types (``_`` in a type is a space in its name).
OBJECT_POOL: tuple[str, ...] = (
    "laptop", "drill", "camera", "screwdriver", "sensor", "battery", "cable", "glove", "helmet",
    "mirror", "notebook", "pen", "thermometer", "syringe", "charger", "torch", "clamp",
    "fire_extinguisher", "tape_measure", "sample", "probe", "keyboard",
)
CONTAINER_POOL: tuple[str, ...] = ("toolbox", "bag", "box", "locker", "drawer", "cabinet")
_FRAMES = ({"front": "+x", "left": "+y", "up": "+z"}, {"front": "+x", "left": "-y", "up": "-z"})
_SPOKES = {"front": (0, 1), "back": (0, -1), "left": (1, 1), "right": (1, -1),
           "above": (2, 1), "below": (2, -1)}


def _axis_vector(frame: dict[str, str], which: str, sign: int) -> np.ndarray:
    ax = frame[which]
    v = np.zeros(3)
    v["xyz".index(ax[1])] = (1 if ax[0] == "+" else -1) * sign
    return v


def _world_vector(frame: dict[str, str], rel: str) -> np.ndarray:
    axis, sign = _SPOKES[rel]
    return _axis_vector(frame, ("front", "left", "up")[axis], sign)


@dataclass
class _Station:
    world: World
    true_connections: list[tuple[str, str]]
    true_places: dict[str, list[str]]


def _r(v: np.ndarray) -> list[float]:
    return [round(float(x), 3) for x in v]


def random_station(rng: random.Random, name: str, n_capsules: tuple[int, int] = (3, 12),
                   n_objects: tuple[int, int] = (2, 10)) -> _Station:
    """A random station: capsules on a tree of hatches, objects placed around anchors."""
    frame = dict(rng.choice(_FRAMES))
    nc = rng.randint(*n_capsules)
    pool = list(CAPSULE_POOL)
    rng.shuffle(pool)
    caps = pool[:min(nc, len(pool))]
    centres: dict[str, np.ndarray] = {}
    edges: list[tuple[str, str]] = []
    steps = [np.array(v, float) * 7.0 for v in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0),
                                                 (0, 0, 1), (0, 0, -1))]
    for k, (cid, _) in enumerate(caps):
        if k == 0:
            centres[cid] = np.zeros(3)
            continue
        for _ in range(50):
            parent = caps[rng.randrange(k)][0]
            c = centres[parent] + rng.choice(steps)
            if all(np.linalg.norm(c - o) > 1.0 for o in centres.values()):
                break
        else:  # crowded: go far out
            parent = caps[k - 1][0]
            c = centres[parent] + np.array([7.0 * k, 0.0, 0.0])
        centres[cid] = c
        edges.append((parent, cid))
    partial = rng.random() < 0.35
    known = [e for e in edges if not partial or rng.random() < 0.5]
    objects: list[dict[str, Any]] = [
        {"id": cid, "type": "capsule", "names": list(names), "position": _r(centres[cid])}
        for cid, names in caps]
    cap_ids = [c for c, _ in caps]
    robot_cap = rng.choice(cap_ids)
    objects.append({"id": "astrobee", "type": "robot", "names": ["astrobee", "robot"], "in": robot_cap,
                    "position": _r(centres[robot_cap] + _world_vector(frame, "back") * 2.0
                                   + _world_vector(frame, "below") * 1.2)})
    no = rng.randint(*n_objects)
    types = list(OBJECT_POOL)
    rng.shuffle(types)
    chosen: list[str] = []
    while len(chosen) < no:
        r = rng.random()
        if r < 0.15:
            chosen.append(rng.choice(CONTAINER_POOL))
        elif r < 0.45 and chosen:
            chosen.append(rng.choice(chosen))   # a twin: same type as an earlier object
        else:
            chosen.append(types.pop() if types else rng.choice(OBJECT_POOL))
    counts: dict[str, int] = {}
    for t in chosen:
        counts[t] = counts.get(t, 0) + 1
    serial: dict[str, int] = {}
    anchors: dict[str, tuple[np.ndarray, list[str]]] = {}   # capsule -> (anchor pos, free spokes)
    containers: list[tuple[str, str, np.ndarray]] = []
    true_places: dict[str, list[str]] = {}
    for t in chosen:
        serial[t] = serial.get(t, 0) + 1
        oid = t if counts[t] == 1 else f"{t}_{serial[t]}"
        obj: dict[str, Any] = {"id": oid, "type": t}
        if containers and t not in CONTAINER_POOL and rng.random() < 0.25:
            cont, cap, pos = rng.choice(containers)
            obj["in"], obj["position"] = cont, _r(pos)
            place = [cont, cap]
        else:
            cap = rng.choice(cap_ids)
            if cap not in anchors:
                anchors[cap] = (centres[cap] + _world_vector(frame, "front") * 0.5,
                                list(_SPOKES))
                pos = anchors[cap][0]
            else:
                anchor, free = anchors[cap]
                if free:
                    rel = free.pop(rng.randrange(len(free)))
                    pos = anchor + _world_vector(frame, rel) * rng.choice((0.5, 0.6, 0.8, 1.4))
                else:
                    pos = anchor + _world_vector(frame, "back") * 2.4 + _world_vector(frame, "left") * 0.3
            obj["in"], obj["position"] = cap, _r(pos)
            place = [cap]
            if t in CONTAINER_POOL:
                containers.append((oid, cap, pos))
        if rng.random() < 0.12:   # the robot does not know where it is
            del obj["in"]
            if rng.random() < 0.5:
                del obj["position"]
        true_places[oid] = place
        objects.append(obj)
    data = {"name": name, "frame": frame, "robot": "astrobee", "objects": objects,
            "connections": [list(e) for e in known]}
    return _Station(world_from_dict(data, source=f"<synth {name}>"), edges, true_places)


# --- utterances -------------------------------------------------------------------------------
_NAV = [("go", "to"), ("go", "into"), ("fly", "to"), ("move", "to"), ("navigate", "to"),
        ("head", "to"), ("travel", "to"), ("return", "to"), ("proceed", "to"), ("float", "to"),
        ("head over", "to"), ("fly over", "to"), ("go back", "to"), ("fly", "into"), ("enter", None)]
_PICK = ["get", "grab", "fetch", "retrieve", "take", "pick up", "collect", "bring", "pick ... up"]
_WRAP = ["", "", "", "please ", "astrobee, ", "astrobee, please ", "can you ", "could you ",
         "would you ", "will you ", "can you please ", "robot, ", "POST"]
_REL_WORDS = {"left": ["to the left of", "on the left of"], "right": ["to the right of", "on the right of"],
              "front": ["in front of"], "back": ["behind"], "above": ["above"],
              "below": ["below", "under", "beneath", "underneath"],
              "near": ["near", "next to", "beside", "close to"], "inside": ["in", "inside", "within"]}
_REL_PREFIX = ["", "", "", "that is ", "which is ", "located "]
_CONN = ["{a} is connected to {b}", "{a} connects to {b}", "{a} is attached to {b}",
         "{a} and {b} are connected", "{a} is joined to {b}", "there is a hatch between {a} and {b}",
         "{a} is linked to {b}", "{a} leads to {b}", "{a} is connected with {b}", "{a} and {b} are linked"]
_LOC = ["{o} is in {p}", "{o} is inside {p}", "{o} is located in {p}", "{o} is stored in {p}",
        "{o} can be found in {p}", "{o} is kept in {p}", "{o} is located inside {p}"]


def _say_capsule(world: World, cid: str, rng: random.Random) -> str:
    alias = rng.choice(world[cid].all_names())
    toks = alias.split()
    if toks[0] == "node":
        return alias
    if len(toks) > 1:
        return f"the {alias}"
    return rng.choice([alias, f"the {alias} capsule", f"the {alias} module"])


def _type_words(t: str) -> str:
    return t.replace("_", " ")


def _descriptions(world: World, oid: str) -> list[tuple[str, str]]:
    same = [o.id for o in world.objects if o.type == world[oid].type]
    by_type: dict[str, list[str]] = {}
    for o in world.objects:
        if not o.is_capsule and o.id != world.robot:
            by_type.setdefault(o.type, []).append(o.id)
    landmarks = [ids[0] for ids in by_type.values() if len(ids) == 1] + list(world.capsule_ids)
    out = []
    for lid in landmarks:
        if lid == oid:
            continue
        lm = world[lid]
        for rel in _REL_WORDS:
            if rel == "inside":
                if not (lm.is_capsule or lm.type in CONTAINER_TYPES):
                    continue
            elif lm.is_capsule:
                continue
            if rel == "near" and relation_holds(world, "inside", oid, lid):
                continue   # "the pen near the bag" for a pen in the bag: true but odd
            if [o for o in same if relation_holds(world, rel, o, lid)] == [oid]:
                out.append((rel, lid))
    return out


def _say_object(world: World, oid: str, rng: random.Random, force_mod: bool = False) -> str | None:
    head = "the " + _type_words(world[oid].type)
    unique = sum(1 for o in world.objects if o.type == world[oid].type) == 1
    if unique and (not force_mod and rng.random() < 0.5):
        return head
    desc = _descriptions(world, oid)
    if not desc:
        return head if unique else None
    rels = sorted({r for r, _ in desc})
    rel = rng.choice(rels)
    lid = rng.choice([l for r, l in desc if r == rel])
    lm = _say_capsule(world, lid, rng) if world[lid].is_capsule else "the " + _type_words(world[lid].type)
    return f"{head} {rng.choice(_REL_PREFIX)}{rng.choice(_REL_WORDS[rel])} {lm}"


def _wrap(core: str, rng: random.Random) -> str:
    w = rng.choice(_WRAP)
    text = core + " please" if w == "POST" else w + core
    if rng.random() < 0.3:
        text = text[0].upper() + text[1:]
    if rng.random() < 0.3:
        text += "?" if w.startswith(MODALS) or ", can" in w else "."
    return text


def _utterance(st: _Station, kind: str, rng: random.Random) -> tuple[str, str, list[str]] | None:
    w = st.world
    if kind == "navigate":
        cid = rng.choice(w.capsule_ids)
        verb, prep = rng.choice(_NAV)
        cap = _say_capsule(w, cid, rng)
        return (_wrap(f"{verb} {cap}" if prep is None else f"{verb} {prep} {cap}", rng),
                f"action(navigate,{cid})", ["navigate"])
    if kind == "pickup":
        cands = [o.id for o in w.objects if o.can_be_picked]
        if not cands:
            return None
        oid = rng.choice(cands)
        np_ = _say_object(w, oid, rng)
        if np_ is None:
            return None
        verb = rng.choice(_PICK)
        core = f"pick {np_} up" if verb == "pick ... up" else f"{verb} {np_}"
        return _wrap(core, rng), f"action(pickup,{oid})", ["pickup"]
    if kind == "connection":
        if not st.true_connections:
            return None
        a, b = rng.choice(st.true_connections)
        if rng.random() < 0.5:
            a, b = b, a
        text = rng.choice(_CONN).format(a=_say_capsule(w, a, rng), b=_say_capsule(w, b, rng))
        x, y = sorted((a, b))
        return text, f"connected({x},{y})", ["declaration", "connection"]
    if kind == "location":
        facts = []
        for oid, places in st.true_places.items():
            if sum(1 for o in w.objects if o.type == w[oid].type) != 1:
                continue
            for p in places:
                if w[p].is_capsule or sum(1 for o in w.objects if o.type == w[p].type) == 1:
                    facts.append((oid, p))
        if not facts:
            return None
        oid, pid = rng.choice(facts)
        p = _say_capsule(w, pid, rng) if w[pid].is_capsule else "the " + _type_words(w[pid].type)
        text = rng.choice(_LOC).format(o="the " + _type_words(w[oid].type), p=p)
        return text, f"located({oid},{pid})", ["declaration", "location"]
    # noun phrase
    cands = [o.id for o in w.objects if not o.is_capsule and o.id != w.robot]
    if not cands:
        return None
    oid = rng.choice(cands)
    np_ = _say_object(w, oid, rng, force_mod=True)
    if np_ is None:
        return None
    return np_, f"object({oid})", ["np"]


_KINDS = ("navigate", "pickup", "connection", "location", "np")
_KIND_WEIGHTS = (0.3, 0.3, 0.14, 0.12, 0.14)


def generate(n: int, seed: int, n_capsules: tuple[int, int] = (3, 12),
             n_objects: tuple[int, int] = (2, 10), per_world: int = 20) -> list[Example]:
    """``n`` synthetic annotated examples over random stations; deterministic for ``seed``.

    Each random station serves about ``per_world`` examples. Worlds are
    inline (``Example.world_ref`` is empty), so :func:`write` stores them in
    the JSONL file. Every example's root grounding is checked against the
    meaning it was generated from.
    """
    if n < 0:
        raise DCGError(f"n must be >= 0, got {n}")
    for name, (lo, hi) in (("n_capsules", n_capsules), ("n_objects", n_objects)):
        if lo < 1 or hi < lo:
            raise DCGError(f"{name} must be (min, max) with 1 <= min <= max, got {(lo, hi)}")
    if n_capsules[1] > len(CAPSULE_POOL):
        raise DCGError(f"n_capsules: at most {len(CAPSULE_POOL)} capsules (the name pool), "
                       f"got {n_capsules[1]}")
    rng = random.Random(seed)
    out: list[Example] = []
    station: _Station | None = None
    used = 0
    failures = 0
    while len(out) < n:
        if station is None or used >= per_world:
            station = random_station(rng, f"synth_{seed}_{len(out)}", n_capsules, n_objects)
            used = 0
            seen: set[str] = set()
        used += 1
        kind = rng.choices(_KINDS, weights=_KIND_WEIGHTS)[0]
        made = _utterance(station, kind, rng)
        if made is None:
            continue
        utt, meaning, tags = made
        key = " ".join(tokenize(utt))
        if key in seen:
            continue
        try:
            tree = annotate(utt, station.world)
        except AnnotationError:
            failures += 1
            if failures > n + 100:
                raise
            continue
        if " ".join(s.text for s in tree.groundings) != meaning:
            raise AssertionError(f"synth: {utt!r} grounds {tree.groundings}, meant {meaning}")
        seen.add(key)
        out.append(Example(id=f"synth-{seed}-{len(out) + 1:06d}", utterance=utt, world=station.world,
                           tree=tree, split="synth", tags=tuple(tags) + ("synthetic",)))
    return out


def write(path: str | Path, examples: Sequence[Example]) -> None:
    """Write examples (with inline worlds) as one JSONL file, atomically."""
    write_split(path, examples)


def main_synth(n: int, seed: int, out: str | Path) -> None:
    """``dcg corpus synth --n N --seed S -o OUT.jsonl``."""
    t0 = time.perf_counter()
    examples = generate(n, seed)
    write(out, examples)
    worlds = len({id(e.world) for e in examples})
    print(f"wrote {len(examples)} synthetic examples over {worlds} random stations to {out} "
          f"in {time.perf_counter() - t0:.1f} s")
