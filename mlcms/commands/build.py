"""``mlcms build``: emit every design's Verilog and print the summary."""


def add_arguments(p):
    p.add_argument("--out", default=None, help="output folder (default build/)")


def run(args):
    from ..build import build_all

    return build_all(out=args.out)
