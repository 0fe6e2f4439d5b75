"""``mlcms loopback``: bad input is one line on stderr and exit 2, on both paths."""

import json

import pytest

from mlcms import cli

OFFSET = "Clock offset must be a number within +-20 % (-0.2 < offset < 0.2), not "
BAD = [
    (["--bit-rate", "0"], "argument --bit-rate: Bit rate must be a positive integer, not 0"),
    (["--bit-rate", "-1"], "argument --bit-rate: Bit rate must be a positive integer, not -1"),
    (["--clk-hz", "0"], "argument --clk-hz: Clock frequency must be a positive integer, not 0"),
    (["--offset", "-1"], f"argument --offset: {OFFSET}-1.0"),
    (["--offset", "nan"], f"argument --offset: {OFFSET}nan"),
    (["--offset", "inf"], f"argument --offset: {OFFSET}inf"),
    (["--offset", "0.5"], f"argument --offset: {OFFSET}0.5"),
    (["--offset", "0.2"], f"argument --offset: {OFFSET}0.2"),
    (["--seed", "-1"], "argument --seed: Seed must be a non-negative integer, not -1"),
    # the receiver's 16x sample tick, not the bit rate, must fit the clock
    (["--bit-rate", "2000000"], "argument --bit-rate: Bit rate 2000000 bit/s needs a 16x sample tick "
     "of 32000000 Hz, above the clock frequency 24756000 Hz (at most 1547250 bit/s)"),
    (["--packets", "0"], "argument --packets: Packet count must be a positive integer, not 0"),
    (["--packets", "-3"], "argument --packets: Packet count must be a positive integer, not -3"),
    (["--ber", "2"], "argument --ber: BER must be a probability in [0, 1], not 2.0"),
    (["--ber", "-0.1"], "argument --ber: BER must be a probability in [0, 1], not -0.1"),
    (["--ber", "nan"], "argument --ber: BER must be a probability in [0, 1], not nan"),
    (["--jitter", "-1"], "argument --jitter: Jitter must be a number of samples in [0, 8), not -1.0"),
    (["--jitter", "8"], "argument --jitter: Jitter must be a number of samples in [0, 8), not 8.0"),
    (["--jitter", "nan"], "argument --jitter: Jitter must be a number of samples in [0, 8), not nan"),
    (["--start-tolerance", "2"], "argument --start-tolerance: invalid choice: 2 (choose from 0, 1)"),
    (["--seed", "x"], "argument --seed: invalid int value: 'x'"),
]


def run_cli(capsys, argv):
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    out, err = capsys.readouterr()
    return e.value.code, out, err


@pytest.mark.parametrize("hdl", [[], ["--hdl"]], ids=["model", "hdl"])
@pytest.mark.parametrize("json_flag", [[], ["--json"]], ids=["table", "json"])
@pytest.mark.parametrize("argv, message", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_argument_is_one_line_on_stderr_and_exit_2(capsys, hdl, json_flag, argv, message):
    # --hdl checks exactly as the model does, before any build or simulation
    code, out, err = run_cli(capsys, ["loopback", *hdl, *json_flag, "--packets", "5", *argv])
    assert code == 2
    assert out == ""
    assert err == f"mlcms loopback: error: {message}\n"


def test_a_missing_simulator_is_one_line(capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("SIM", "icarus")
    monkeypatch.setenv("PATH", str(tmp_path))  # no iverilog here
    code, out, err = run_cli(capsys, ["loopback", "--hdl", "--json", "--packets", "5"])
    assert (code, out) == (2, "")
    assert err == ("mlcms loopback: error: --hdl needs a simulator: "
                   "SIM=icarus, but iverilog/vvp are not on the PATH\n")


def test_an_unknown_simulator_is_one_line(capsys, monkeypatch):
    monkeypatch.setenv("SIM", "modelsim")
    code, out, err = run_cli(capsys, ["loopback", "--hdl", "--packets", "5"])
    assert (code, out) == (2, "")
    assert err == ("mlcms loopback: error: --hdl needs a simulator: "
                   "SIM must be one of verilator, icarus, not 'modelsim'\n")


def test_json_is_the_only_thing_on_stdout(capsys):
    assert cli.main(["loopback", "--json", "--packets", "20"]) == 0
    out, _ = capsys.readouterr()
    r = json.loads(out)
    assert r["packets"] == 20 and not any(k.startswith("hdl_") for k in r)


def test_table_names_false_starts_as_such(capsys):
    # A clean line: every packet arrives, and the START windows beyond one
    # per packet are false STARTs (decoded and dropped), not lost packets.
    assert cli.main(["loopback", "--packets", "600", "--seed", "3"]) == 0
    out, _ = capsys.readouterr()
    rows = dict(line.strip().split("  ", 1) for line in out.splitlines())
    rows = {k.strip(): v.strip() for k, v in rows.items()}
    assert rows["received ok"] == "600" and rows["dropped (lost packets)"].startswith("0 ")
    seen = int(rows["START seen"].split()[0])
    false = int(rows["false STARTs"].split(":")[0])
    assert seen == 600 + false
    assert "no packet is lost" in rows["false STARTs"]


def test_hdl_takes_an_offset_that_gives_an_odd_transmitter_period(sim_name, capsys):
    # 40394 ps / 1.15 = 35125 ps: a cocotb Clock cannot have an odd period
    # (this was the "cocotb assertion" of --offset 0.5: 26929 ps); the bench
    # rounds the period to the nearest even picosecond (25 ppm).
    assert cli.main(["loopback", "--hdl", "--json", "--packets", "5", "--offset", "0.15"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["packets"] == 5 and r["dropped"] == 5   # far outside the receiver's +-4 %, as the model


def test_the_model_takes_any_offset_the_line_model_represents(capsys):
    assert cli.main(["loopback", "--json", "--packets", "5", "--offset", "0.15"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["packets"] == 5 and r["dropped"] == 5  # far outside the receiver's +-4 %
