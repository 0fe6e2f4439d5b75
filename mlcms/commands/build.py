"""``mlcms build``: every core and board design, bitstreams and the summary."""

from ..cli import UsageError


def add_arguments(p):
    from firmware.boards import BOARDS
    from firmware.designs import DESIGNS

    p.add_argument("--board", default="icebreaker", choices=(*BOARDS, "all"),
                   help="board to build the designs for (default icebreaker)")
    p.add_argument("--design", action="append", choices=tuple(DESIGNS), default=None,
                   help="only this design (repeatable; default all: " + ", ".join(DESIGNS) + ")")
    p.add_argument("--no-cores", action="store_true",
                   help="skip the per-core table (lint, size and Fmax of each core alone)")
    p.add_argument("--out", default=None, help="output folder (default build/)")


def check(args):
    from pathlib import Path

    if args.out is not None:
        out = Path(args.out)
        if out.exists() and not out.is_dir():
            raise UsageError(f"argument --out: {args.out} is a file, not a folder")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise UsageError(f"argument --out: cannot make {args.out} ({e.strerror})") from None


def run(args):
    from firmware.boards import BOARDS

    from ..build import build_all

    boards = BOARDS if args.board == "all" else (args.board,)
    return build_all(out=args.out, boards=boards, designs=args.design, with_cores=not args.no_cores)
