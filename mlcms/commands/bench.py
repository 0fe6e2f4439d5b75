"""``mlcms bench AREA [--quick]``."""

from .. import bench


def add_arguments(p):
    p.add_argument("area", choices=(*bench.AREAS, "all"), help="what to measure")
    p.add_argument("--quick", action="store_true",
                   help="smaller runs, same keys. Measured on this shared 2-core machine while busy: "
                        "cpt 11 s, control 14 s (load 4), actuator 26 s with its cache, link 84 s (load 7.5), "
                        "motion 170 s with its Verilog compiled, "
                        "system 44-58 s with its 4 designs built (load 2; 143 s at load 4; 6 min 42 s with none: 4 "
                        "Verilator compiles, load 5; the full run 4 min 50 s to 7 min 12 s, built) (docs/<area>.md)")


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
