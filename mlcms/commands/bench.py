"""``mlcms bench AREA [--quick]``."""

from .. import bench


def add_arguments(p):
    p.add_argument("area", choices=(*bench.AREAS, "all"), help="what to measure")
    p.add_argument("--quick", action="store_true",
                   help="smaller runs, same keys. Measured on this shared 2-core machine: "
                        "cpt 11 s, control 14 s (load 4), actuator 26 s with its cache (busy), link 19 s "
                        "(load 1), motion 32 s with its Verilog compiled (load 1), "
                        "system 33 s with its 4 designs built, 89 s with none (4 Verilator compiles; the "
                        "full run 2 min 27 s, built; load 1-2) (docs/<area>.md)")


def run(args):
    areas = bench.AREAS if args.area == "all" else (args.area,)
    missing = []
    for area in areas:
        try:
            __import__(f"mlcms.bench.{area}")
        except ModuleNotFoundError as e:
            if e.name == f"mlcms.bench.{area}":
                missing.append(area)
                continue
            raise
        bench.run(area, args.quick)
    if missing:
        print(f"error: no benchmark for {', '.join(missing)} yet")
        return 1
    return 0
