"""``dcg corpus annotate`` (draft examples from a model) and ``dcg corpus add`` (append checked drafts).

Workflow::

    dcg corpus annotate --model runs/models/default --world iss "go to node two" -o draft.jsonl
    $EDITOR draft.jsonl            # check and correct every phrase's grounding set
    dcg corpus add draft.jsonl --corpus data/corpus --split train

``annotate`` parses each utterance with the model's parser, grounds every
phrase with the model (``Grounder.load(DIR).ground``) and writes one draft
example per utterance (the corpus's JSONL format, tagged ``draft``). With
``--parse-only``, or when the model directory has no grounder, phrases get
empty grounding sets ``{}`` for a person to fill in; ``--corpus`` fits a parser
on that corpus's training trees when there is no model at all.

``add`` checks the drafts exactly as ``dcg corpus validate`` checks a corpus,
in the context of the target corpus (its worlds, symbol space and labels),
refuses ids already used (in the corpus or twice in the draft), and appends
them to the split file atomically: all the drafts or nothing. The ``draft``
tag is dropped on the way in (adding is the check).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import re
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from pipeline.commands import output_file

DRAFT_TAG = "draft"
_SPLIT_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*\Z")


def register_actions(csub: argparse._SubParsersAction) -> None:
    a = csub.add_parser(
        "annotate", help="parse and ground utterances into draft examples to check",
        description="Parse each utterance, ground every phrase with the model, and write draft "
                    "examples (JSONL, tagged 'draft') for a person to check and correct.")
    a.add_argument("utterances", nargs="*", metavar="UTTERANCE", help="utterances to annotate")
    a.add_argument("--input", "-i", metavar="FILE", help="a file of utterances, one a line ('-': stdin)")
    a.add_argument("--model", metavar="DIR", help="a trained model directory (grounder and parser/)")
    a.add_argument("--corpus", metavar="CORPUS",
                   help="with no --model: fit a parser on this corpus's trees (parse-only drafts)")
    a.add_argument("--world", required=True, metavar="WORLD",
                   help="world name (configs/worlds or the corpus's worlds/) or a world YAML path")
    a.add_argument("--parse-only", action="store_true", help="do not ground: every set is {}")
    a.add_argument("--id-prefix", default="draft", help="prefix of the draft ids (default: draft)")
    a.add_argument("-o", "--output", metavar="FILE", type=output_file,
                   help="write the drafts here (atomically); default stdout")
    a.set_defaults(func=run_annotate)
    d = csub.add_parser(
        "add", help="validate checked drafts and append them to a corpus split",
        description="Validate draft examples as 'dcg corpus validate' does, in the target corpus, "
                    "and append them to CORPUS/SPLIT.jsonl atomically (all or nothing).")
    d.add_argument("draft", metavar="DRAFT", help="a JSONL file of checked draft examples")
    d.add_argument("--corpus", required=True, metavar="DIR", help="the corpus directory")
    d.add_argument("--split", required=True, metavar="NAME", help="split to append to (e.g. train)")
    d.set_defaults(func=run_add)


# --- annotate ------------------------------------------------------------------------------
def _utterances(args: argparse.Namespace) -> list[str]:
    from dcg.errors import DCGError

    out = list(args.utterances)
    if args.input:
        if args.input == "-":
            text = sys.stdin.read()
        else:
            from dcg.readers import read_text

            text = read_text(args.input, what="utterance", error=DCGError)
        out += [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not out:
        raise DCGError("nothing to annotate: give utterances or --input FILE")
    return out


def _world_ref(ref: str) -> str:
    """How the draft names the world: a bare name as given, a YAML path by its file stem."""
    p = Path(ref)
    if p.suffix in (".yaml", ".yml") or "/" in ref:
        return p.stem
    return ref


def draft_id(prefix: str, utterance: str, world: str) -> str:
    digest = hashlib.sha1(f"{world}\n{utterance}".encode()).hexdigest()[:8]
    return f"{prefix}-{digest}"


class _Annotator:
    """Parser (and grounder, when there is one) behind ``annotate``."""

    def __init__(self, model: str | None, corpus: str | None, parse_only: bool):
        from dcg.errors import DCGError, ModelError

        self.grounder = None
        self.parser: Any = None     # set below, or __init__ raises
        if model:
            mdir = Path(model)
            if not parse_only and (mdir / "model.json").is_file():
                from train import Grounder

                self.grounder = Grounder.load(mdir)
                self.parser = self.grounder.parser
            if self.parser is None:
                from dcg.parse import UtteranceParser

                pdir = mdir / "parser" if (mdir / "parser").is_dir() else mdir
                self.parser = UtteranceParser.load(pdir)
        elif corpus:
            from dcg.corpus import load_corpus
            from dcg.parse import UtteranceParser

            c = load_corpus(corpus)
            examples = c.split("train") if "train" in c.splits else c.examples
            self.parser = UtteranceParser().fit([e.tree for e in examples])
        else:
            raise DCGError("annotate needs --model DIR (a trained model or a parser directory) "
                           "or --corpus CORPUS to fit a parser on")
        if self.parser is None:
            raise ModelError(f"{model}: the model has no parser")

    def tree(self, utterance: str, world) -> Any:
        if self.grounder is not None:
            tree = self.parser.parse(utterance)
            return self.grounder.ground_tree(tree, world, utterance).tree
        return self.parser.parse(utterance).with_groundings({})


def make_drafts(utterances: Iterable[str], world_ref: str, annotator: _Annotator,
                id_prefix: str = "draft", search: Iterable[str | Path] = ()) -> list[dict[str, Any]]:
    from dcg.world import resolve_world

    world = resolve_world(world_ref, list(search))
    name = _world_ref(world_ref)
    drafts = []
    seen: dict[str, int] = {}
    for u in utterances:
        tree = annotator.tree(u, world)
        ex_id = draft_id(id_prefix, u, name)
        seen[ex_id] = seen.get(ex_id, 0) + 1
        if seen[ex_id] > 1:
            ex_id = f"{ex_id}-{seen[ex_id]}"
        drafts.append({"id": ex_id, "utterance": u, "world": name, "tree": tree.to_string(),
                       "tags": [DRAFT_TAG]})
    return drafts


def run_annotate(args: argparse.Namespace) -> int:
    from dcg.world import atomic_write_text
    from pipeline.harness.progress import each, stage

    utterances = _utterances(args)
    with stage(f"loading the parser{' and grounder' if args.model and not args.parse_only else ''}"):
        annotator = _Annotator(args.model, args.corpus, args.parse_only)
    search = [Path(args.corpus) / "worlds", Path(args.corpus)] if args.corpus else []
    drafts = make_drafts(each("annotating", utterances, unit="utterances"), args.world, annotator,
                         args.id_prefix, search)
    text = "".join(json.dumps(d, ensure_ascii=False) + "\n" for d in drafts)
    if args.output:
        atomic_write_text(args.output, text)
        how = "grounded by the model" if annotator.grounder is not None else "parsed only: fill in every {}"
        print(f"{args.output}: {len(drafts)} draft example(s) ({how}); check them, then "
              f"`dcg corpus add {args.output} --corpus DIR --split NAME`", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


# --- add -------------------------------------------------------------------------------------
def check_drafts(draft: str | Path, corpus_dir: str | Path, split: str):
    """(valid draft examples as JSON dicts, problems) for drafts going into a corpus."""
    from dcg.corpus import Corpus, _parse_line, validate_corpus
    from dcg.errors import DCGError, Problem

    draft, root = Path(draft), Path(corpus_dir)
    if not root.is_dir():
        raise DCGError(f"{root}: no such corpus directory")
    if not _SPLIT_NAME.match(split):
        raise DCGError(f"split name {split!r} must be letters, digits, '_', '-' or '.'")
    from dcg.readers import read_text

    lines = read_text(draft, what="draft", error=DCGError).splitlines()
    has_splits = any(root.glob("*.jsonl"))
    if has_splits:
        corpus, corpus_problems = validate_corpus(root)
        if corpus_problems:
            raise DCGError(f"{root}: the corpus itself has {len(corpus_problems)} problem(s) (first: "
                           f"{corpus_problems[0]}); run `dcg corpus validate {root}` and fix it first")
    else:
        from dcg.corpus import PHRASE_LABELS, POS_TAGS, _read_manifest

        m = _read_manifest(root)
        corpus = Corpus(root=root, examples=[], symbol_space=m.get("symbol_space", "astrobee"),
                        phrase_labels=PHRASE_LABELS | frozenset(m.get("phrase_labels", ())),
                        pos_tags=POS_TAGS | frozenset(m.get("pos_tags", ())))
    ids = {e.id: e.source for e in corpus}
    problems: list = []
    worlds: dict = {}
    search = [root / "worlds", root]
    good: list[dict] = []
    for lineno, line in enumerate(lines, 1):
        if not line.strip() or line.lstrip().startswith("//"):
            continue
        n_before = len(problems)
        ex = _parse_line(line, str(draft), lineno, split, corpus, worlds, search, problems)
        if ex is None:
            if len(problems) == n_before:
                problems.append(Problem(str(draft), lineno, "invalid example"))
            continue
        if ex.id in ids:
            problems.append(Problem(str(draft), lineno, f"duplicate id {ex.id!r} (already at {ids[ex.id]})"))
            continue
        ids[ex.id] = f"{draft}:{lineno}"
        d = json.loads(line)
        tags = [t for t in d.get("tags", []) if t != DRAFT_TAG]
        if tags:
            d["tags"] = tags
        else:
            d.pop("tags", None)
        good.append(d)
    if not good and not problems:
        problems.append(Problem(str(draft), None, "no examples in the draft"))
    return good, problems


def add_drafts(draft: str | Path, corpus_dir: str | Path, split: str) -> int:
    """Validate and append; raises :class:`dcg.errors.CorpusError` (nothing written) on any problem."""
    from dcg.errors import CorpusError
    from dcg.world import atomic_write_text

    good, problems = check_drafts(draft, corpus_dir, split)
    if problems:
        raise CorpusError(problems, f"{draft}: {len(problems)} problem(s); nothing was added")
    path = Path(corpus_dir) / f"{split}.jsonl"
    old = path.read_text(encoding="utf-8") if path.is_file() else ""
    if old and not old.endswith("\n"):
        old += "\n"
    new = old + "".join(json.dumps(d, ensure_ascii=False) + "\n" for d in good)
    atomic_write_text(path, new)
    return len(good)


def run_add(args: argparse.Namespace) -> int:
    from pipeline.harness.progress import stage

    with stage(f"checking {args.draft} against {args.corpus}"):
        n = add_drafts(args.draft, args.corpus, args.split)
    print(f"{Path(args.corpus) / (args.split + '.jsonl')}: added {n} example(s)")
    return 0
