"""Whether a reading covers what was said: a task reading that leaves part of the utterance out is
never acted on.

A multi-step utterance has more parts than a single command, and a grounder that misses one of
them still produces a well-formed task: "keep circling the lab and unity" read as a one-off visit,
"go to harmony without going via destiny" read as a plain navigation, "first the cupola, then
columbus" read in any order. Each of these flies something nobody asked for. So before acting on a
reading the grounder checks it against the words, the way a careful listener would:

==================  =============================================  ==============================
the words say       e.g.                                           the reading must have
==================  =============================================  ==============================
an order            then, first, after that, in that order, next   an order (a sequence) or a
                                                                   before/after constraint
repetition          patrol, again, laps, rounds, over and over     a patrol
avoidance           without, avoid, not through, stay out, skip    an avoidance
a reaction          whenever, every time, calls, closed, blocked   a reaction or an until/after
a capsule           "... and the cupola"                           that capsule
an open question    whether; confirm if, check if, see if          nothing: the words ask, so no
                                                                   command or fact is acted on
a yes/no question   "does your graph have ...", "is columbus       nothing (an auxiliary first, then
                    joined to ...", "has the drill been moved"     not "you"/"it"/"there")
an embedded         "tell me where the drill has got to",          nothing: a question, even with
wh-question         "do you know what's in harmony"                a verb of fetching in it
a negated place     "the hammer is not in the crate, ..."          a place other than the one denied
a delivery          "carry the toolbox to the cupola"              nothing: taking an object to a
                                                                   place is not a pick-up
a hatch to operate  "open the hatch to node 3 so I can go in"      nothing: not a flight
a question of ways  "is there a passage from esprit to the         nothing: asked, not told
                    airlock?"
a negated command   "do not bring the toolbox", "never go to ..."  nothing: the words say not to
==================  =============================================  ==============================

One reading is made, not withheld, from the same cues: :func:`lone_visit_command` reads a lone
``visit(X)`` as the trip to X it says ("head over to columbus for me") when none of the cues above
is there, X is the only module named and a verb of motion or a goal word comes before it.

The cues are closed lists of words (below), not learnt: they only ever *withhold* action, so a cue
that fires wrongly costs a "did you mean" and never a wrong flight. Single commands are checked
only where such a cue comes with a second capsule ("head over to harmony without going via
destiny"), so ordinary commands ("go to columbus when you get a chance") are unaffected.
"""

from __future__ import annotations

from collections.abc import Sequence

from .kinds import Kind
from .symbols import ACTION, Symbol
from .tasks import Order, Task
from .world import World

ORDER_WORDS = frozenset({"then", "first", "firstly", "next", "afterwards", "afterward", "finally", "lastly",
                         "order", "followed", "second", "third", "last", "1st", "2nd", "3rd", "thereafter",
                         "subsequently"})
REPEAT_WORDS = frozenset({"patrol", "patrolling", "patrols", "again", "repeat", "repeatedly", "rounds", "laps",
                          "lap", "circuit", "circuits", "circling", "circle", "loop", "loops", "looping",
                          "forth", "indefinitely", "continuously", "endlessly", "cycle", "cycling", "shuttle",
                          "shuttling", "recurring", "forever"})
AVOID_WORDS = frozenset({"without", "avoid", "avoiding", "avoids", "never", "skip", "skipping", "bypass",
                         "bypassing", "clear", "steer", "no-go"})
#: two-word avoidance cues: "not through", "stay out", "keep out", "away from", ...
AVOID_PAIRS = frozenset({("not", "through"), ("not", "via"), ("not", "thru"), ("no", "entering"),
                         ("stay", "out"), ("keep", "out"), ("stay", "away"), ("keep", "away"),
                         ("away", "from"), ("don't", "enter"), ("dont", "enter"), ("not", "enter")})
REACT_WORDS = frozenset({"whenever", "calls", "call", "calling", "called", "pings", "ping", "closed", "blocked",
                         "shut", "jammed", "sealed"})
REACT_PAIRS = frozenset({("every", "time"), ("each", "time"), ("as", "soon")})


#: "confirm whether the airlock connects to halo", "check if the drill is in the jem": the content is
#: asked about, not asserted or commanded
ASK_WORDS = frozenset({"whether"})
ASK_PAIRS = frozenset({(verb, "if") for verb in ("confirm", "check", "verify", "see", "wonder", "ask")}
                      | {(verb, wh) for verb in ("me", "us", "wonder", "ask", "remind")
                         for wh in ("where", "where's", "what", "what's", "which", "whether")})
#: "do you know where ..." asks; "I don't know where it is, could you fetch it" does not
ASK_TRIPLES = frozenset({("you", "know", wh) for wh in ("where", "where's", "what", "what's", "which", "whether")})
#: "carry the toolbox to the cupola", "bring the drill over to harmony": taking an object somewhere,
#: which the robot cannot do, is not a pick-up (a delivery verb, then a goal preposition before a module)
DELIVERY_VERBS = frozenset({"carry", "carrying", "bring", "bringing", "take", "taking", "move", "moving",
                            "deliver", "delivering", "haul", "transport", "ferry", "drag", "relocate", "shift"})
GOAL_PREPOSITIONS = frozenset({"to", "into", "onto"})
#: "open the hatch to node 3": operating a hatch is not flying through it
HATCH_VERBS = frozenset({"open", "opening", "close", "closing", "shut", "unlock", "lock", "seal", "unseal"})
HATCH_NOUNS = frozenset({"hatch", "hatches", "door", "doors", "hatchway"})
#: "is there a passage from esprit to the airlock?": asks about a way, does not declare one
WAY_NOUNS = frozenset({"passage", "passageway", "hatch", "connection", "way", "link", "path", "route", "door",
                       "tunnel", "opening", "hatchway"})
#: words that deny what follows ("not in the crate", "isn't in the bag", "no longer in")
DENIAL_WORDS = frozenset({"not", "isn't", "aren't", "wasn't", "weren't", "ain't", "never", "longer", "nowhere"})


#: an auxiliary that opens a yes/no question about something other than the listener ("does your
#: graph have an edge ...", "is harmony joined to ..."); "is it possible for you to ...", "would you"
#: and "can you" stay requests
YES_NO_OPENERS = frozenset({"does", "did", "is", "are", "was", "were", "has", "have", "doesn't", "isn't"})
_LISTENER = frozenset({"you", "u", "ya", "it", "there", "we", "i", "possible", "ok", "okay"})


def _asks_yes_no(tokens: Sequence[str]) -> bool:
    words = [w for w in tokens if w not in ("astrobee", "robot", "hey", "ok", "okay", "so", "um", "uh")]
    return len(words) > 1 and words[0] in YES_NO_OPENERS and words[1] not in _LISTENER


#: "see if you can find your way to destiny" asks the listener to do it: an ask pair followed by
#: the listener and a modal is a request
_REQUEST_AFTER_ASK = frozenset({(you, modal) for you in ("you", "u") for modal in ("can", "could", "would")})


def _asks_whether(tokens: Sequence[str]) -> bool:
    """"confirm whether ...", "check if the drill is ...", "do you know where ..."; not "see if
    you can fly to harmony"."""
    if any(t in ASK_WORDS for t in tokens):
        return True
    for i, pair in enumerate(zip(tokens, tokens[1:])):
        if pair in ASK_PAIRS and tuple(tokens[i + 2:i + 4]) not in _REQUEST_AFTER_ASK:
            return True
    return any(tri in ASK_TRIPLES for tri in zip(tokens, tokens[1:], tokens[2:]))


#: "do not bring the toolbox", "never go to columbus", "please don't": a negated command
_NEGATED_OPENERS = frozenset({("do", "not"), ("don't",), ("dont",), ("never",), ("do", "n't")})
_ADDRESS = frozenset({"astrobee", "robot", "bee", "please", "pls", "hey", "ok", "okay", "houston", "so", "and", "but",
                      "um", "uh", "oh"})


def _opens_with_a_negation(tokens: Sequence[str]) -> bool:
    words = [t for t in tokens if t not in _ADDRESS]
    return any(tuple(words[:len(opener)]) == opener for opener in _NEGATED_OPENERS)


def _asks_for_a_way(tokens: Sequence[str]) -> bool:
    """"is there a passage ...", "are there any hatches ...": a question about a connection."""
    return any(a in ("is", "are") and b == "there" and (c in WAY_NOUNS or d in WAY_NOUNS)
               for a, b, c, d in zip(tokens, tokens[1:], tokens[2:], list(tokens[3:]) + [""]))


def _delivers(tokens: Sequence[str], world: World) -> bool:
    """A delivery verb, and after it a goal preposition right before a module's mention."""
    from .chunker import find_mentions

    verbs = [i for i, t in enumerate(tokens) if t in DELIVERY_VERBS]
    if not verbs:
        return False
    for m in find_mentions(list(tokens), world):
        if m.kind == "capsule" and m.start > verbs[0] + 1:
            before = [t for t in tokens[max(0, m.start - 3):m.start] if t not in ("the", "over", "back")]
            if before and before[-1] in GOAL_PREPOSITIONS:
                return True
    return False


def _has(tokens: Sequence[str], words: frozenset[str], pairs: frozenset[tuple[str, str]] = frozenset()) -> bool:
    if any(t in words for t in tokens):
        return True
    return any((a, b) in pairs for a, b in zip(tokens, tokens[1:]))


def _named_capsules(tokens: Sequence[str], world: World) -> set[str]:
    from .chunker import find_mentions  # the chunker's own name matching, so both agree on mentions

    out: set[str] = set()
    for m in find_mentions(list(tokens), world):
        if m.kind == "capsule" and len(m.ids) == 1:
            out |= set(m.ids)
    return out


def _denied_places(tokens: Sequence[str], world: World) -> set[str]:
    """Places the words deny something is in: a mention with a denial word at most three words
    before it ("not in the crate", "isn't inside the bag any more")."""
    from .chunker import find_mentions

    out: set[str] = set()
    for m in find_mentions(list(tokens), world):
        if len(m.ids) == 1 and any(t in DENIAL_WORDS or t.endswith("n't") for t in tokens[max(0, m.start - 3):m.start]):
            out |= set(m.ids)
    return out


#: words right before a module's mention that make it a goal ("head over to columbus", "I need you in
#: the lab")
GOAL_WORDS = frozenset({"to", "into", "in", "toward", "towards", "over", "onto"})


#: conditions that a lone visit leaves out ("proceed to i-hab; should the hatch be closed, ...")
_CONDITION_PAIRS = frozenset({("if", "the"), ("should", "the"), ("in", "case")})


def lone_visit_command(tokens: Sequence[str], world: World, root: Sequence[Symbol]) -> Symbol | None:
    """``action(navigate,X)`` when the root is a lone ``visit(X)`` that the words make a plain trip:
    X is the only module named, a verb of motion or a goal word stands right before X, and no word
    asks for something the robot cannot do ("could you pressurize the airlock" is not a trip to the
    airlock) or for more than one trip (an order, a repetition, an avoidance, a reaction); else None."""
    from .chunker import find_mentions
    from .lexicon import word_classes

    if len(root) != 1 or root[0].cls != "visit":
        return None
    target = str(root[0].args[0])
    capsules = [m for m in find_mentions(list(tokens), world) if m.kind == "capsule"]
    if {x for m in capsules for x in m.ids} != {target}:
        return None
    if any("unsupported" in word_classes(t) for t in tokens) or _has(tokens, ORDER_WORDS | REPEAT_WORDS) \
            or _has(tokens, AVOID_WORDS | REACT_WORDS, AVOID_PAIRS | REACT_PAIRS) \
            or _has(tokens, frozenset(), _CONDITION_PAIRS):
        return None
    motion = any("motion" in word_classes(t) for t in tokens)
    goal = any(target in m.ids and any(t in GOAL_WORDS for t in tokens[max(0, m.start - 2):m.start])
               for m in capsules)
    return Symbol.make(ACTION, "navigate", target) if motion or goal else None


def uncovered(tokens: Sequence[str], world: World, root: Sequence[Symbol], kind: Kind,
              task: Task | None) -> str | None:
    """What the words say that the reading to be acted on leaves out (a reason), or None."""
    if kind.acts and (_asks_whether(tokens) or _asks_yes_no(tokens) or _asks_for_a_way(tokens)):
        return "the words ask whether something is so; they do not say it is, or ask me to do it"
    if kind.acts and _opens_with_a_negation(tokens):
        return "the words say not to"
    if kind == Kind.ACTION:
        acts = [s for s in root if s.kind == ACTION]
        if any(s.args[0] == "pickup" for s in acts) and _delivers(tokens, world):
            return "the words ask me to take an object somewhere, which I cannot do; I can only pick it up"
        if any(s.args[0] == "navigate" for s in acts) and _has(tokens, HATCH_VERBS) and _has(tokens, HATCH_NOUNS):
            return "the words ask me to operate a hatch, which I cannot do"
    if kind == Kind.DECLARATIVE:
        denied = _denied_places(tokens, world)
        places = {str(sym.args[1]) for sym in root if sym.cls == "located"}
        if places & denied:
            return f"the words say the object is not in {', '.join(sorted(places & denied))}"
    if kind == Kind.TASK and task is not None:
        named = _named_capsules(tokens, world) - {world.robot_capsule}
        missing = sorted(named - task.capsules())
        if missing:
            return f"the reading leaves out {', '.join(missing)}"
        ordered = task.order == Order.SEQUENCE or task.avoid_until or task.avoid_after or task.reactions
        if len(task.visits) > 1 and not ordered and _has(tokens, ORDER_WORDS):
            return "the words give an order the reading leaves out"
        if task.visits and not task.patrol and _has(tokens, REPEAT_WORDS):
            return "the words ask for repetition the reading leaves out"
        if not (task.avoid or task.avoid_until or task.avoid_after) and _has(tokens, AVOID_WORDS, AVOID_PAIRS):
            return "the words ask to avoid something the reading leaves out"
        if not (task.reactions or task.avoid_until or task.avoid_after) and _has(tokens, REACT_WORDS, REACT_PAIRS):
            return "the words ask for a reaction the reading leaves out"
        return None
    if kind == Kind.ACTION:
        acts = [s for s in root if s.kind == ACTION]
        if len(acts) != 1 or acts[0].args[0] != "navigate":
            return None
        others = _named_capsules(tokens, world) - {str(acts[0].args[1]), world.robot_capsule}
        if not others:
            return None
        for words, pairs, what in ((AVOID_WORDS, AVOID_PAIRS, "an avoidance"), (REPEAT_WORDS, frozenset(), "a patrol"),
                                   (ORDER_WORDS, frozenset(), "several stops")):
            if _has(tokens, words, pairs):
                return f"the words ask for {what} over {', '.join(sorted(others))}, which a single trip leaves out"
    return None
