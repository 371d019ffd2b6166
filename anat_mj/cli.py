"""The ``anat-mj`` command line. Exit codes: 0 done, 2 invalid input, 3 diverged."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from anat_mj.errors import AnatError

EXIT_OK = 0
EXIT_INVALID = 2
EXIT_DIVERGED = 3


def _cmd_model(args: argparse.Namespace) -> int:
    from anat_mj.model import to_xml

    xml = to_xml(trunk=args.trunk, prismatic=not args.no_prismatic, wrist=not args.no_wrist)
    if args.output is None:
        sys.stdout.write(xml)
        return EXIT_OK
    out = Path(args.output)
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(xml)
    tmp.replace(out)  # never leave a half-written model behind
    print(f"wrote {out}", file=sys.stderr)
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="anat-mj",
        description="MuJoCo testbench for FDI and FTC of the modular ANAT manipulator.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    model = sub.add_parser("model", help="write an assembled ANAT arm as MJCF")
    model.add_argument("--trunk", type=int, default=3, help="rotary trunk modules, 1..32")
    model.add_argument("--no-prismatic", action="store_true", help="no lift joint q1")
    model.add_argument("--no-wrist", action="store_true", help="no 3-DOF wrist")
    model.add_argument("-o", "--output", help="file to write (default: stdout)")
    model.set_defaults(func=_cmd_model)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except AnatError as exc:
        print(f"anat-mj: error: {exc}", file=sys.stderr)
        return EXIT_INVALID


if __name__ == "__main__":
    raise SystemExit(main())
