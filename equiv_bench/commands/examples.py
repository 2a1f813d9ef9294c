"""``examples``: write the shipped systems, designs, experiments and models into a folder."""

from __future__ import annotations

import argparse
from pathlib import Path

from equiv_bench.examples import FOLDERS, write_examples


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("examples", help="write the shipped systems, designs, experiments and models into a folder")
    p.add_argument("folder", type=Path, metavar="DIR", help="where to write experiments/, models/ and docs/ (created if absent)")
    p.add_argument("--force", action="store_true", help="replace the example files in an existing DIR/experiments, DIR/models and DIR/docs (your other files there stay)")
    p.set_defaults(func=cmd_examples)


def cmd_examples(args: argparse.Namespace) -> int:
    written = write_examples(args.folder, force=args.force)
    print(f"wrote {len(written)} files into {args.folder}/ ({', '.join(f + '/' for f in FOLDERS)})")
    print(f"  try: cd {args.folder} && equiv-bench run experiments/rigid_arm_sliding_mode.yaml")
    return 0
