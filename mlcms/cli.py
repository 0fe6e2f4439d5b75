"""``mlcms``: the project's single command.

Each sub-command lives in ``mlcms/commands/<name>.py`` and provides
``add_arguments(parser)`` and ``run(args) -> int``. Modules are imported only
when their command runs, so ``mlcms --help`` stays fast.
"""

import argparse
import importlib
import sys

#: name -> (module, one-line help)
COMMANDS = {
    "build": ("mlcms.commands.build", "generate Verilog (and bitstreams) and print the summary"),
    "loopback": ("mlcms.commands.loopback", "run the real-time link end to end"),
    "bench": ("mlcms.commands.bench", "run a benchmark and write build/bench/AREA.json"),
    "cpt": ("mlcms.commands.cpt", "contactless power transfer study (plots and summary)"),
    "actuator": ("mlcms.commands.actuator", "planar actuator commutation study (plots)"),
}


def _parser():
    parser = argparse.ArgumentParser(prog="mlcms", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.set_defaults(_module=module)
    return parser, sub


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    parser, sub = _parser()
    # Parse once to learn the command, then let that module add its options.
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in COMMANDS:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
    name = argv[0]
    module = importlib.import_module(COMMANDS[name][0])
    p = sub.choices[name]
    module.add_arguments(p)
    args = parser.parse_args(argv)
    return int(module.run(args) or 0)


if __name__ == "__main__":
    sys.exit(main())
