"""``mlcms bench AREA [--quick] [--verbose]``."""

from .. import bench
from ..cli import UsageError


#: What --help says of the --quick run times (measured; docs/<area>.md).
QUICK_TIMES = ("Measured on this shared 2-core machine: cpt 11 s, control 14 s (load 4), actuator 26 s with "
               "its cache (busy), link 19 s (load 1), motion 32 s with its Verilog compiled (load 1), system "
               "69 s with its 6 designs built (load 0.5; over the one-minute aim since the two-pair runs), "
               "3 min 4 s with none (6 Verilator compiles, the machine busy with a test run) (docs/<area>.md)")


def add_arguments(p):
    p.add_argument("area", choices=(*bench.AREAS, "all"), help="what to measure")
    p.add_argument("--quick", action="store_true", help=f"smaller runs, same keys. {QUICK_TIMES}")
    p.add_argument("--verbose", action="store_true",
                   help="print every figure of the run (dotted keys), not only the headline table")


def _areas(args):
    return bench.AREAS if args.area == "all" else (args.area,)


def check(args):
    """build/bench/ (and what each area writes besides) writable, before any work."""
    for area in _areas(args):
        try:
            bench.check(area)
        except ModuleNotFoundError as e:
            if e.name != f"mlcms.bench.{area}":
                raise
        except UsageError as e:
            raise UsageError(f"bench {area}: {e}") from None


def run(args):
    missing = []
    for area in _areas(args):
        try:
            __import__(f"mlcms.bench.{area}")
        except ModuleNotFoundError as e:
            if e.name == f"mlcms.bench.{area}":
                missing.append(area)
                continue
            raise
        bench.run(area, args.quick, verbose=args.verbose)
    if missing:
        print(f"error: no benchmark for {', '.join(missing)} yet")
        return 1
    return 0
