"""Figures and tables in docs/ that are derived from data are held to it."""

from mlcms import ROOT


def test_firmware_doc_pin_maps_are_the_constraint_files():
    from firmware.boards import pin_tables_markdown

    doc = (ROOT / "docs" / "firmware.md").read_text()
    assert pin_tables_markdown() in doc, "docs/firmware.md's pin maps differ from constraints/*.toml"


# --------------------------------------------------------------------------
# Every command the docs show still runs: parsed and checked (the expensive
# ones), run with small sizes (the cheap ones)

import re
import shlex

import pytest

#: Placeholders of the docs' command lines -> a value to try.
PLACEHOLDERS = {"N": "10", "D": "selftest", "R": "1280000", "B": "0", "S": "1", "P": "/dev/ttyUSB1", "DIR": "{tmp}/dir",
                "FILE": "{tmp}/waves.vcd"}
#: Commands that need a board or a built bitstream: parsed only.
HARDWARE = ("monitor", "program")


def shown_commands():
    """``(file, line, argv)`` of every ``mlcms`` command in a code block of
    README.md and docs/*.md (fenced, or indented four spaces)."""
    found = []
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        fenced = False
        for line in path.read_text().splitlines():
            if line.lstrip().startswith("```"):
                fenced = not fenced
                continue
            if not (fenced or line.startswith("    ")):
                continue
            m = re.match(r"\s*(?:\$\s+)?(?:\.venv/bin/)?mlcms\s+([a-z].*)", line)
            if not m or re.match(r"[a-z]+:", m.group(1)):      # an output line, not a command
                continue
            text = m.group(1).split("#")[0].split(">")[0]
            # [--opt VALUE] optional parts are tried in; a|b alternatives: the first
            text = re.sub(r"\[([^\]]*)\]", r"\1", text)
            text = re.sub(r"(\S+)\|\S+", r"\1", text)
            found.append((path.relative_to(ROOT).as_posix(), line.strip(), shlex.split(text)))
    return found


def _argv(argv, tmp):
    return [PLACEHOLDERS.get(a, a).format(tmp=tmp) for a in argv]


def test_the_docs_show_commands():
    commands = {argv[0] for _, _, argv in shown_commands()}
    from mlcms.cli import COMMANDS

    assert commands == set(COMMANDS), f"commands no code block shows: {set(COMMANDS) - commands}"


@pytest.mark.parametrize("where, line, argv", shown_commands(), ids=lambda v: v if isinstance(v, str) else None)
def test_every_command_the_docs_show_parses_and_passes_its_checks(where, line, argv, tmp_path, monkeypatch):
    import importlib

    from mlcms import cli

    monkeypatch.chdir(ROOT)
    argv = _argv(argv, tmp_path)
    parser, sub = cli._parser()
    module = importlib.import_module(cli.COMMANDS[argv[0]][0])
    module.add_arguments(sub.choices[argv[0]])
    try:
        args = parser.parse_args(argv)
        if argv[0] not in HARDWARE and hasattr(module, "check"):
            module.check(args)
    except SystemExit as e:
        pytest.fail(f"{where}: `{line}` no longer parses (exit {e.code})")
    except (cli.UsageError, TypeError, ValueError) as e:
        if "simulator" in str(e):
            pytest.skip(str(e))
        pytest.fail(f"{where}: `{line}` fails its checks: {e}")


LOOPBACK_MODEL = [c for c in shown_commands() if c[2][0] == "loopback" and "--hdl" not in c[2]]


@pytest.mark.parametrize("where, line, argv", LOOPBACK_MODEL, ids=lambda v: v if isinstance(v, str) else None)
def test_every_model_loopback_the_docs_show_runs(where, line, argv, capsys):
    """The cheap ones run, with 200 packets."""
    from mlcms import cli

    if "--packets" in argv:
        argv[argv.index("--packets") + 1] = "200"
    else:
        argv = [*argv, "--packets", "200"]
    assert cli.main(argv) == 0, f"{where}: `{line}`"
    assert capsys.readouterr().out


@pytest.mark.parametrize("command", ["build", "verilog", "program", "loopback", "bench", "cpt", "actuator",
                                     "control", "monitor", "system"])
def test_every_command_has_help(command, capsys):
    from mlcms import cli

    with pytest.raises(SystemExit) as e:
        cli.main([command, "--help"])
    assert e.value.code == 0 and f"usage: mlcms {command}" in capsys.readouterr().out


def test_the_readme_lists_every_command():
    from mlcms.cli import COMMANDS

    readme = {argv[0] for where, _, argv in shown_commands() if where == "README.md"}
    assert readme == set(COMMANDS), f"README.md shows no {sorted(set(COMMANDS) - readme)}"


def test_the_readme_warns_that_a_first_actuator_run_takes_about_an_hour():
    from mlcms.commands.actuator import TIMES

    text = " ".join((ROOT / "README.md").read_text().split())
    assert "A first `mlcms actuator` (without `--quick`) takes about an hour" in text
    assert f"({TIMES['first'].removeprefix('about ')} measured" in text


def test_link_doc_names_the_uplink_bits_the_payload_layout_has():
    """docs/link.md once called uplink bit 63 reserved; the design sends the watchdog bit there."""
    from contract.payload import UPLINK

    doc = " ".join((ROOT / "docs" / "link.md").read_text().split())
    bit63 = next(f.name for f in UPLINK.values() if f.offset <= 63 < f.offset + f.width)
    assert bit63 == "watchdog"
    assert "applied; 63 the watchdog bit" in doc and "applied; 63 reserved" not in doc


def test_firmware_doc_states_the_setpoint_bound_the_platform_bench_checks():
    import sim.firmware.platform_bench as bench

    bound = 1 + bench.COMM_ROUND + bench.COMM_LATENCY + 2 * bench.DAC_LOOP
    doc = " ".join((ROOT / "docs" / "firmware.md").read_text().split())
    assert (f"the worst case of {bound} cycles: 1 (the setpoint register) + up to one commutator round "
            f"({bench.COMM_ROUND}) until the motor's channel is sampled + its compute "
            f"({bench.COMM_LATENCY}, `MultiCommutatorModel.latency_cycles`) + two DAC loops "
            f"(2 x {bench.DAC_LOOP})") in doc
    assert "(604)" not in doc and "(630)" not in doc


def test_firmware_doc_states_the_block_sizes_of_the_readme_build_table():
    """docs/firmware.md's per-block sizes are those of README's core table
    (the `make build` run the two docs quote), so one cannot go stale alone."""
    table = {}
    for line in (ROOT / "README.md").read_text().splitlines():
        m = re.match(r"\s+(\w+)\s+clean\s+(\d+)\s", line)
        if m:
            table[m.group(1)] = int(m.group(2))
    doc = " ".join((ROOT / "docs" / "firmware.md").read_text().split())
    for phrase in (f"the receiver ({table['link_rx']} cells alone)",
                   f"the transmitter ({table['link_tx_triggered']})",
                   f"register file ({table['ground_regfile']} alone",
                   f"the SPI frame ({table['ground_spi_frame']})",
                   f"the selector ({table['cpt_primary_selector']})",
                   f"the triggered transmitter ({table['link_tx_triggered']})"):
        assert phrase in doc, f"docs/firmware.md does not say {phrase!r} (README's build table)"
