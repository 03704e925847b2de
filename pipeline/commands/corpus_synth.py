"""``dcg corpus synth``: a seeded synthetic corpus for benchmarks and scale tests.

Synthetic examples are kept apart from the hand-checked corpus: they go to the
file you name, never into data/corpus's splits.
"""

from __future__ import annotations

import argparse

from pipeline.commands import output_file, plain_text


def register_actions(csub: argparse._SubParsersAction) -> None:
    p = csub.add_parser("synth", help="generate a seeded synthetic corpus (benchmarks only)",
                        description=plain_text(__doc__))
    p.add_argument("--n", type=int, default=10000, help="number of examples (default 10000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("-o", "--output", required=True, type=output_file, help="output JSONL file (worlds inline)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from dcg.corpora.synth import main_synth
    from dcg.errors import DCGError
    from pipeline.harness.progress import stage

    if args.n < 1:
        raise DCGError(f"--n must be at least 1, got {args.n}")
    with stage(f"generating {args.n} synthetic examples"):
        main_synth(args.n, args.seed, args.output)   # prints what it wrote
    return 0
