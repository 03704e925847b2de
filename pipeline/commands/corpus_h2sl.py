"""``dcg corpus import-h2sl DIR OUT`` and ``dcg corpus export-h2sl CORPUS OUT_DIR``."""

from __future__ import annotations

import argparse

from pipeline.commands import output_dir


def register_actions(csub: argparse._SubParsersAction) -> None:
    i = csub.add_parser(
        "import-h2sl", help="convert an h2sl XML corpus into a corpus directory",
        description="Convert h2sl example files (DIR/*.xml, sorted by name; excluded_* skipped) into "
                    "a corpus directory OUT: corpus.yaml (symbol_space: observed), h2sl.yaml (symbol "
                    "dictionary and h2sl world attributes), worlds/*.yaml and one split file.")
    i.add_argument("src", metavar="DIR", help="a directory of h2sl example_*.xml files (or one file)")
    i.add_argument("out", metavar="OUT", type=output_dir, help="the corpus directory to write")
    i.add_argument("--split", default="all", help="name of the split file to write (default: all)")
    i.add_argument("--force", action="store_true", help="overwrite a corpus already in OUT")
    i.add_argument("--no-validate", action="store_true", help="skip validating the written corpus")
    i.set_defaults(func=run_import)
    e = csub.add_parser(
        "export-h2sl", help="write a corpus as h2sl XML files",
        description="Write every example of CORPUS as OUT_DIR/<id>.xml in h2sl's format; an imported "
                    "corpus re-imports to the same trees, grounding sets and worlds.")
    e.add_argument("corpus", metavar="CORPUS", help="a corpus directory or split file")
    e.add_argument("out", metavar="OUT_DIR", type=output_dir, help="directory for the XML files")
    e.set_defaults(func=run_export)


def run_import(args: argparse.Namespace) -> int:
    from dcg.corpora.h2sl import import_h2sl
    from pipeline.commands.corpus import report_validation
    from pipeline.harness.progress import stage

    with stage(f"importing the h2sl examples of {args.src}"):
        report = import_h2sl(args.src, args.out, split=args.split, force=args.force)
    print(report.summary())
    if args.no_validate:
        return 0
    return report_validation(args.out)


def run_export(args: argparse.Namespace) -> int:
    from dcg.corpora.h2sl import export_h2sl
    from pipeline.harness.progress import stage

    with stage(f"writing {args.corpus} as h2sl files"):
        n = export_h2sl(args.corpus, args.out)
    print(f"{args.out}: wrote {n} h2sl example file(s)")
    return 0
