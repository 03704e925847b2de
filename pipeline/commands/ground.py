"""``dcg ground --model DIR --world WORLD [--json] UTTERANCE | --input FILE | --tree TREE``."""

from __future__ import annotations

import argparse
import json
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("ground", help="ground utterances or phrase trees in a world with a trained model",
                       description="Ground an utterance (parsed by the model's parser), each line of a "
                                   "file, or a bracketed phrase tree, and print the root symbols, their "
                                   "kind, every phrase's groundings and the time taken.")
    p.add_argument("utterance", nargs="*", help="the utterance (words; quote it or not)")
    p.add_argument("--model", required=True, help="model directory written by `dcg train`")
    p.add_argument("--world", required=True, help="a world YAML file or the name of one in configs/worlds")
    p.add_argument("--input", help="a file with one utterance per line ('-' for stdin)")
    p.add_argument("--tree", action="append", default=[], help="a bracketed phrase tree, e.g. "
                   "'(VP (VB go) (PP (TO to) (NP (DT the) (NN jem))))' (repeatable)")
    p.add_argument("--beam", type=int, default=None, help="beam width (default: the model's)")
    p.add_argument("--json", action="store_true", help="one JSON object per utterance")
    p.set_defaults(func=run)


#: What each kind of utterance (dcg.kinds.Kind) means for the robot, for the text output's first line.
KIND_WORDS = {
    "action": "a command: the robot acts on it",
    "task": "a multi-step task: the robot acts on it",
    "declarative": "a fact: the robot updates its world model",
    "question": "a question: answered in words, nothing is done",
    "negated": "a negated command: nothing is done",
    "social": "thanks or small talk: nothing is done",
    "stop": "stop: the robot holds position",
    "unsupported": "a request the robot cannot do",
    "concept": "no command, fact or question: nothing is done",
    "unknown": "not understood: nothing is done",
}


def _print_text(g) -> None:
    kind = str(g.kind)
    head = f"{g.utterance!r}: {kind}" + (f" ({KIND_WORDS[kind]})" if kind in KIND_WORDS else "")
    print(f"{head}  [{g.latency_ms:.3f} ms, log-probability {g.score:.3f}]")
    print("  root: " + (" ".join(s.text for s in g.root) or "{} (nothing)"))
    if g.reason:
        print(f"  reason: {g.reason}")
    for p in g.phrases:
        syms = " ".join(f"{s.text}:{pr:.3f}" for s, pr in zip(p.symbols, p.probabilities)) or "{}"
        print(f"  ({p.label} {' '.join(p.words)})  {syms}")


def load_grounder(model_dir: str, beam: int | None = None):
    """A trained grounder, with the beam width overridden if ``beam`` is given."""
    from dcg.errors import DCGError
    from train import Grounder

    grounder = Grounder.load(model_dir)
    if beam is not None:
        if beam < 1:
            raise DCGError("--beam must be at least 1")
        grounder.beam_width = beam
    return grounder


def run(args: argparse.Namespace) -> int:
    from dcg.errors import DCGError
    from dcg.tree import parse_tree
    from dcg.world import resolve_world

    grounder = load_grounder(args.model, args.beam)
    world = resolve_world(args.world)
    jobs: list[tuple[str, str]] = []         # (kind of input, text)
    jobs += [("tree", t) for t in args.tree]
    if args.input:
        from dcg.readers import read_text

        lines = sys.stdin.readlines() if args.input == "-" else \
            read_text(args.input, what="input", error=DCGError).splitlines()
        jobs += [("text", line.rstrip("\n")) for line in lines if line.strip()]
    if args.utterance:
        jobs.append(("text", " ".join(args.utterance)))
    if not jobs:
        jobs.append(("text", ""))   # an empty utterance gets an 'unknown' answer, not a usage error
    for kind, text in jobs:
        if kind == "tree":
            g = grounder.ground_tree(parse_tree(text), world)
        else:
            g = grounder.ground(text, world)
        if args.json:
            print(json.dumps(g.to_json()))
        else:
            _print_text(g)
    return 0
