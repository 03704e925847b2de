"""Write written/tasks.jsonl: task utterances over the training worlds (never iss, free_*).

Phrasing frames written by hand, per task pattern, in several voices (crew, ground on a
radio loop, terse, chatty, Lang2LTL-style short forms); capsule names and aliases come
from the world files at random. Not a blind writer's work: see ../README.md. Run, then
build_written.py:

    .venv/bin/python data/corpus/authoring/write_tasks.py data/corpus/authoring/written/tasks.jsonl
"""
import json, random, sys
from common import CORPUS, REPO  # first: puts this checkout on sys.path
from dcg.world import resolve_world

WORLDS = ["paper_full", "paper_partial", "jem_two_drills", "iss_columbus", "iss_uslab", "jem_stack",
          "node_hub", "station_partial", "train_tiangong", "train_mars_base"]
rng = random.Random(17)
W = {w: resolve_world(w, [CORPUS / "worlds", REPO / "configs" / "worlds"]) for w in WORLDS}
ARTICLE = {"cupola", "jem", "us lab", "japanese experiment module", "japanese module", "european lab",
           "european laboratory", "american laboratory", "us laboratory", "hab", "habitat", "garage",
           "greenhouse", "workshop", "med bay", "medical bay", "rover garage", "machine shop", "grow room",
           "wentian lab", "mengtian lab", "core module", "sick bay", "habitat module", "workshop module",
           "greenhouse module", "rover bay", "crew ship", "shenzhou capsule", "tianhe core module",
           "wentian laboratory", "mengtian laboratory", "kibo module", "columbus module", "harmony module"}

def name(w, c):
    o = W[w][c]
    opts = [n for n in o.all_names() if n != "astrobee"] + [c.replace("_", " ")]
    n = rng.choice(opts)
    cap = rng.random() < 0.35
    if n in ARTICLE and rng.random() < 0.8:
        n = "the " + n
    if cap:
        n = " ".join(x.upper() if x in ("us", "jem") else x.capitalize() if x not in ("the",) else x for x in n.split())
    return n

# (voice, frame, meaning); {A},{B},{C},{D} distinct capsules; {X} a capsule to avoid
F = {
 "seq2": [
  "go to {A} and then to {B}", "Go to {A}, then {B}.", "fly to {A} then {B}", "head over to {A} and then {B}, please",
  "first {A}, then {B}", "Astrobee, proceed to {A}, after that {B}, over.", "go to {A} followed by {B}",
  "I need you in {A} and then in {B}", "stop by {A} and then continue to {B}", "can you go to {A} and after that go to {B}?",
  "{A} first, then {B}", "move to {A}, next {B}", "please visit {A} and then {B}", "make your way to {A}, then on to {B}",
  "hop over to {A} and then swing by {B}", "go to {A} then go to {B}", "visit {A} then {B}",
  "get to {A}, and afterwards head to {B}", "Houston to Astrobee: transit to {A}, then {B}. Over.",
  "ok so first go to {A}, then {B}", "could you pop into {A} and then {B} for me?", "fly {A} then {B}",
  "go to {A} and after that to {B}", "{A} then {B} please", "start at {A} and then go on to {B}",
 ],
 "seq3": [
  "go to {A}, then {B}, then {C}", "fly to {A}, then {B}, and finally {C}", "visit {A} then {B} then {C}",
  "make your way to {A}, after that {B}, then {C}", "Astrobee, route: {A}, then {B}, then {C}. Over.",
  "head to {A} and then {B} and then {C}", "first {A}, then {B}, and then {C}",
  "go to {A}, then go to {B}, then go to {C}", "could you go to {A}, then {B}, and lastly {C}?",
  "stop at {A}, next {B}, and finally {C}",
 ],
 "seq4": ["go to {A}, then {B}, then {C}, then {D}", "visit {A} then {B} then {C} and finally {D}"],
 "any2": [
  "visit {A} and {B}", "go to {A} and {B}", "Visit {A} and {B}, in any order.", "I need you to check in at {A} and {B}, order doesn't matter",
  "make sure you get to both {A} and {B}", "swing by {A} and {B}, whichever order you like", "go to both {A} and {B}",
  "please visit {A} and {B} at some point", "fly to {A} and {B}", "stop by {A} and {B}", "you need to visit {A} and {B} today",
  "Astrobee, Houston, request you visit {A} and {B}, any order, over.",
 ],
 "any3": [
  "visit {A}, {B} and {C}", "go to {A}, {B}, and {C}", "swing by {A}, {B} and {C} in whatever order",
  "I want you to visit {A}, {B} and {C} at some point", "check on {A}, {B} and {C}, any order is fine",
  "get to {A}, {B} and {C} eventually",
 ],
 "goal_avoid": [
  "fly to {A} without passing through {X}", "go to {A} but avoid {X}", "head to {A}, avoiding {X}",
  "get to {A} without going through {X}", "go to {A} and stay out of {X}", "go to {A}, but don't pass through {X}",
  "move to {A} without entering {X}", "Astrobee, proceed to {A}, avoid {X}, over.", "take me to {A} but keep out of {X}",
  "go to {A}, and stay away from {X}", "fly to {A}, do not go through {X}", "go to {A} but never enter {X}",
  "route to {A} bypassing {X}", "head for {A} without flying through {X} please",
  "I need you in {A}, but don't go through {X}, the crew is working there",
 ],
 "avoid": [
  "never go to {X}", "avoid {X}", "stay out of {X}", "keep out of {X} at all times", "never enter {X}",
  "Stay away from {X}.", "never fly through {X}", "avoid {X} from now on", "keep clear of {X}",
  "you must never go into {X}", "steer clear of {X}", "stay out of {X} and {Y}", "avoid {X} and {Y}",
  "never go to {X} or {Y}",
 ],
 "seq_avoid": [
  "go to {A} and then {B} without passing through {X}", "fly to {A}, then {B}, but avoid {X}",
  "visit {A} and then {B}, and stay out of {X}", "go to {A} then {B}, never entering {X}",
 ],
 "any_avoid": ["visit {A} and {B} but avoid {X}", "go to {A} and {B} without passing through {X}",
               "visit {A} and {B}, and never go to {X}"],
 "until": [
  "do not go to {A} until you visit {B}", "stay out of {A} until you have been to {B}",
  "don't enter {A} before visiting {B}", "avoid {A} until you reach {B}", "don't go into {A} until you've been in {B}",
  "keep out of {A} till you get to {B}", "do not enter {A} until you have visited {B}",
  "never go to {A} until you visit {B}", "don't fly to {A} before you've been to {B}",
 ],
 "after": [
  "once you have visited {A}, never enter {B}", "after visiting {A}, stay out of {B}", "once you've been in {A}, avoid {B}",
  "once you reach {A}, never go to {B}", "after you leave {A}, stay away from {B}",
  "as soon as you have been to {A}, keep out of {B}", "once you get to {A}, don't go through {B}",
 ],
 "patrol2": [
  "patrol between {A} and {B}", "keep going back and forth between {A} and {B}", "fly between {A} and {B} again and again",
  "go to {A} and {B} over and over", "patrol {A} and {B}", "keep visiting {A} and {B}", "keep visiting {A} and {B} forever",
  "shuttle between {A} and {B} continuously", "Astrobee, patrol between {A} and {B} until further notice, over.",
  "go back and forth between {A} and {B}", "alternate between {A} and {B} repeatedly", "do rounds between {A} and {B}",
  "visit {A} and {B} again and again",
 ],
 "patrol1": ["keep visiting {A}", "keep going back to {A}", "visit {A} again and again", "patrol {A}",
             "keep checking on {A} over and over", "go to {A} repeatedly"],
 "patrol3": ["patrol {A}, then {B}, then {C}", "keep going to {A}, then {B}, then {C}, in a loop",
             "go to {A}, then {B}, then {C}, again and again", "loop: {A}, then {B}, then {C}, forever"],
 "crew": [
  "whenever the crew calls, come to {A}", "if someone calls you, go to {A}", "every time a crew member calls, fly to {A}",
  "when the crew pings you, head to {A}", "any time I call, come to {A}", "whenever somebody calls for you, go to {A}",
  "each time the commander calls, report to {A}", "if the crew calls, come straight to {A}",
  "whenever anyone calls, fly over to {A}", "Astrobee, whenever the crew calls, report to {A}, over.",
 ],
 "goal_crew": [
  "go to {B}, but whenever the crew calls come to {A}", "head to {B}; if someone calls, go to {A}",
  "fly to {B}, and whenever the crew calls, come to {A}",
 ],
 "patrol_crew": ["patrol between {B} and {C}, and whenever the crew calls, report to {A}",
                 "keep visiting {B} and {C}, but if the crew calls, come to {A}"],
 "hatch": [
  "go to {G}, but if the hatch to {B} is closed wait in {A}", "head to {G}; if the hatch between {A} and {B} is shut, stay in {A}",
  "fly to {G}. in case the hatch into {B} is blocked, hold in {A}", "go to {G}, and if the hatch from {A} to {B} is closed, wait in {A}",
  "proceed to {G}; should the hatch to {B} be sealed, wait in {A}", "make your way to {G}, but if the {B} hatch is closed, stay in {A}",
  "go to {G}. if you find the hatch between {A} and {B} closed, wait in {A} instead",
 ],
 "onvisit": [
  "whenever you have been in {A}, go to {B} afterwards", "every time you visit {A}, go to {B}",
  "each time you leave {A}, go to {B} later", "whenever you finish in {A}, head to {B}",
  "after each visit to {A}, go to {B} at some point",
 ],
 "onvisitnext": [
  "each time you leave {A}, go straight to {B}", "after each visit to {A}, head directly to {B}",
  "as soon as you leave {A}, fly straight to {B}", "whenever you exit {A}, go immediately to {B}",
  "every time you've been in {A}, go straight to {B} next",
 ],
}

def meaning(kind, c):
    A, B, C, D, X, Y, G = (c.get(k) for k in "ABCDXYG")
    return {
        "seq2": f"sequence {A} {B}", "seq3": f"sequence {A} {B} {C}", "seq4": f"sequence {A} {B} {C} {D}",
        "any2": f"visit {A} {B}", "any3": f"visit {A} {B} {C}", "goal_avoid": f"navigate {A} ; avoid {X}",
        "avoid": None, "seq_avoid": f"sequence {A} {B} ; avoid {X}", "any_avoid": f"visit {A} {B} ; avoid {X}",
        "until": f"avoid_until {A} {B}", "after": f"avoid_after {A} {B}", "patrol2": f"patrol {A} {B}",
        "patrol1": f"patrol {A}", "patrol3": f"patrol {A} {B} {C}", "crew": f"on crew_call {A}",
        "goal_crew": f"navigate {B} ; on crew_call {A}", "patrol_crew": f"patrol {B} {C} ; on crew_call {A}",
        "hatch": f"navigate {G} ; on hatch_closed {A} {B} {A}", "onvisit": f"on visit {A} {B}",
        "onvisitnext": f"on visit_next {A} {B}",
    }[kind]

COUNTS = {"seq2": 60, "seq3": 30, "seq4": 12, "any2": 36, "any3": 18, "goal_avoid": 50, "avoid": 30, "seq_avoid": 12,
          "any_avoid": 8, "until": 30, "after": 22, "patrol2": 34, "patrol1": 14, "patrol3": 10, "crew": 26,
          "goal_crew": 20, "patrol_crew": 6, "hatch": 30, "onvisit": 14, "onvisitnext": 14}
out, seen = [], set()
for kind, n in COUNTS.items():
    tries = 0
    while n > 0 and tries < 5000:
        tries += 1
        frame = rng.choice(F[kind])
        w = rng.choice([x for x in WORLDS if len(W[x].capsule_ids) >= (4 if kind in ("seq4", "seq_avoid", "patrol_crew") else 3)])
        caps = list(W[w].capsule_ids)
        if kind == "hatch":
            conns = sorted(W[w].connections)
            if not conns or len(caps) < 3:
                continue
            a, b = rng.choice(conns)
            if rng.random() < 0.5:
                a, b = b, a
            g = rng.choice([x for x in caps if x not in (a, b)])
            c = {"A": a, "B": b, "G": g}
        else:
            rng.shuffle(caps)
            need = sum(1 for k in "ABCD" if "{" + k + "}" in frame)
            if kind in ("goal_avoid", "seq_avoid", "any_avoid"):
                need += 1
            if need > len(caps):
                continue
            c = dict(zip("ABCD", caps))
            if kind in ("goal_avoid", "seq_avoid", "any_avoid"):
                c["X"] = caps[sum(1 for k in "ABCD" if "{" + k + "}" in frame)]
            if kind == "avoid":
                c = {"X": caps[0], "Y": caps[1]}
        text = frame.format(**{k: name(w, v) for k, v in c.items()})
        if rng.random() < 0.12 and not text.endswith(("?", ".")):
            text = rng.choice(["astrobee, ", "hey astrobee, ", "ok, ", "alright, ", "Astrobee: "]) + text
        m = meaning(kind, c)
        if kind == "avoid":
            m = f"avoid {c['X']} {c['Y']}" if "{Y}" in frame else f"avoid {c['X']}"
        key = (w, text.lower())
        if key in seen:
            continue
        seen.add(key)
        out.append({"world": w, "utterance": text, "meaning": m})
        n -= 1
rng.shuffle(out)
from dcg.world import atomic_write_text  # noqa: E402
atomic_write_text(sys.argv[1], "".join(json.dumps(d, ensure_ascii=False) + "\n" for d in out))
print(len(out))
