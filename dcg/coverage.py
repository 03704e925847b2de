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
==================  =============================================  ==============================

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


def uncovered(tokens: Sequence[str], world: World, root: Sequence[Symbol], kind: Kind,
              task: Task | None) -> str | None:
    """What the words say that the reading to be acted on leaves out (a reason), or None."""
    if kind.acts and (_has(tokens, ASK_WORDS, ASK_PAIRS) or _asks_yes_no(tokens)
                      or any(tri in ASK_TRIPLES for tri in zip(tokens, tokens[1:], tokens[2:]))):
        return "the words ask whether something is so; they do not say it is, or ask me to do it"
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
