"""``mlcms loopback``: the link end to end on the host model."""

import json


def add_arguments(p):
    p.add_argument("--bit-rate", type=int, default=1_280_000, help="bit/s (default 1280000)")
    p.add_argument("--clk-hz", type=int, default=24_756_000, help="receiver clock, Hz (default 24756000)")
    p.add_argument("--packets", type=int, default=2000)
    p.add_argument("--ber", type=float, default=0.0, help="independent bit error rate")
    p.add_argument("--offset", type=float, default=0.0, help="transmitter clock offset, e.g. 0.01 = +1 %%")
    p.add_argument("--jitter", type=float, default=0.0, help="peak edge jitter, receiver samples")
    p.add_argument("--start-tolerance", type=int, default=0, choices=(0, 1))
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.add_argument("--hdl", action="store_true",
                   help="run on the simulated gateware (not available yet: see docs/link.md)")


def run(args):
    if args.hdl:
        print("error: --hdl is not implemented yet; the gateware is held against this model "
              "by the cocotb benches (make test)")
        return 2
    from host.link import loopback

    from ..progress import bar

    with bar(args.packets, "loopback", unit="pkt", enabled=not args.json) as b:
        try:
            r = loopback.run(bit_rate=args.bit_rate, clk_hz=args.clk_hz, packets=args.packets,
                             ber=args.ber, offset=args.offset, jitter=args.jitter,
                             start_tolerance=args.start_tolerance, seed=args.seed, progress=b.update)
        except (ValueError, TypeError) as e:
            print(f"error: {e}")
            return 2
    if args.json:
        print(json.dumps(r, sort_keys=True))
        return 0
    print(format_table(r))
    return 0


def format_table(r):
    lat = ("-" if r["latency_us_mean"] is None
           else f"{r['latency_us_mean']:.2f} us mean, {r['latency_us_max']:.2f} us max")
    rows = [
        ("bit rate", f"{r['bit_rate'] / 1e6:.3f} Mbit/s on a {r['clk_hz'] / 1e6:.3f} MHz clock"),
        ("channel", f"BER {r['ber']:g}, offset {r['offset'] * 100:+.2f} %, jitter {r['jitter_samples']:g} samples"),
        ("packets sent", r["packets"]),
        ("received ok", r["ok"]),
        ("received corrected", r["corrected"]),
        ("dropped", f"{r['dropped']} ({100 * r['dropped'] / r['packets']:.3f} %)"),
        ("undetected (wrong payload)", r["undetected"]),
        ("receiver drops ecc/code/crc", f"{r['ecc']} / {r['code']} / {r['crc']}"),
        ("START seen", r["start_seen"]),
        ("latency latch -> valid", lat),
    ]
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{w}}  {v}" for k, v in rows)
