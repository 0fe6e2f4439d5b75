"""``mlcms system``: bad input is one line on stderr and exit 2 before any
work; a run prints pure JSON with ``--json`` and writes the bench's keys
(docs/system.md)."""

import json

import pytest

from mlcms import ROOT, cli
from tests.test_commands import run

BIT_RATE = 1_280_000
#: The keys of build/bench/system.json (issue 12), and the run's own figures.
KEYS = {"loop_delay_us", "jitter_us", "dac_delay_us", "watchdog_us_max", "packets", "packets_lost",
        "undetected", "garbage_enables"}


@pytest.mark.parametrize("argv, message", [
    (["--packets", "0"], "argument --packets: Packet count must be an integer in 1..5000, not 0"),
    (["--packets", "-3"], "argument --packets: Packet count must be an integer in 1..5000, not -3"),
    (["--packets", "2.5"], "argument --packets: invalid int value: '2.5'"),
    (["--rate", "1000000"],
     "argument --rate: Bit rate must be one of 768000, 1024000, 1280000, 1536000, not 1000000"),
    (["--ber", "0.6"], "argument --ber: BER must be a number in 0..0.5, not 0.6"),
    (["--ber=-1e-3"], "argument --ber: BER must be a number in 0..0.5, not -0.001"),
    (["--ber", "nan"], "argument --ber: BER must be a number in 0..0.5, not nan"),
    (["--mode", "async"], "argument --mode: invalid choice: 'async' (choose from 'sync', 'free')"),
    (["--seed", "-1"], "argument --seed: Seed must be a non-negative integer, not -1"),
])
def test_bad_argument_is_one_line_on_stderr_exit_2(capsys, tmp_path, argv, message):
    code, out, err = run(capsys, ["system", "--out", str(tmp_path / "o"), *argv])
    assert (code, out, err) == (2, "", f"mlcms system: error: {message}\n")
    assert not (tmp_path / "o").exists()


def test_out_that_is_a_file_is_refused_before_any_work(capsys, tmp_path):
    f = tmp_path / "a_file"
    f.write_text("keep me")
    code, out, err = run(capsys, ["system", "--packets", "5", "--out", str(f)])
    assert (code, out) == (2, "")
    assert err == f"mlcms system: error: --out {str(f)!r} is a file, not a folder\n"
    assert f.read_text() == "keep me"


def test_a_failed_run_is_one_line_exit_1_and_writes_nothing(capsys, tmp_path, monkeypatch):
    from mlcms.bench import system as bench

    def fails(*args, **kwargs):
        raise bench.RunFailed("1280000 bit/s sync: system: 3 DAC updates no host model explains")

    monkeypatch.setattr(bench, "run", fails)
    out_dir = tmp_path / "o"
    out_dir.mkdir()
    (out_dir / "system.json").write_text("earlier")
    assert cli.main(["system", "--packets", "5", "--json", "--out", str(out_dir)]) == 1
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines()[-1] == ("mlcms system: error: the system bench's checks failed: "
                                    "1280000 bit/s sync: system: 3 DAC updates no host model explains")
    assert [p.name for p in out_dir.iterdir()] == ["system.json"]
    assert (out_dir / "system.json").read_text() == "earlier"


def test_the_run_says_why_a_frame_of_a_clean_run_is_not_answered():
    """BER 0, 10 frames: frame 0 reaches the DAC but has no answer by design,
    counted apart; the uplink's false START is no dropped decode (the
    figures of `mlcms system --packets 10` at 1.28 Mbit/s, sync)."""
    from mlcms.commands.system import _details

    r = {"bit_rate": BIT_RATE, "mode": "sync", "frames": 10, "control_hz": 8000, "ber": 0.0,
         "ppm": [50.0, -50.0], "settle_frames": 4, "down_taken": 10, "up_taken": 14, "answered": 9,
         "errors_injected": [0, 0], "unanswered_by_design": [0],
         "dac_delay_by_frame_us": {str(k): 108.0 for k in range(10)},
         "loop_delay_by_frame_us": {str(k): 169.6 for k in range(1, 10)},
         "platform_counters": {"corrected": 0, "ecc": 0, "code": 0, "crc": 0, "false_start": 0},
         "ground_counters": {"corrected": 0, "ecc": 0, "code": 0, "crc": 0, "false_start": 1}}
    text = " ".join(_details(r).split())
    assert ("answered 9 of 9 frames that get an answer (the uplink carrying their enables back reached the "
            "ground) no answer by design frame 0: its downlink packet came while the platform's uplink sent "
            "a filler") in text
    assert ("14 packets taken by the ground (0 corrected; 0 dropped decodes (packets lost to ecc/code/crc); "
            "1 false START (a START pattern inside or between packets: not a lost packet, docs/link.md))") in text
    # a frame lost for another reason is named as such, not as one by design
    r["loop_delay_by_frame_us"].pop("5")
    r["answered"] = 8
    assert "answered 8 of 9 frames that get an answer (the uplink carrying their enables back reached the " \
           "ground); not answered: frame 5 no answer" in " ".join(_details(r).split())


def setpoint_bound_cycles(bit_rate, clk_hz=24_756_000):
    """docs/firmware.md's bound on a frame's end (the SCLK edge of MOSI bit
    63) to its first DAC update, synchronised, cycles: (least, most)."""
    import sim.firmware.platform_bench as platform
    from host.ground.spi_frame import latch_cycles
    from mlcms.bench.system import sclk_hz_for

    bit = clk_hz / bit_rate
    # CS_n's fall to the trigger (1..2), the latch, less the frame's 64 SCLK periods
    spi = [c + latch_cycles(clk_hz, bit_rate) - 64 * clk_hz / sclk_hz_for(bit_rate) for c in (1, 2)]
    # latch to packet.valid: 106.5 bit times and 11 cycles, a 16x sample either
    # way (the platform's phase), 0.3 for the crystals and the radio
    air = [106.5 * bit + 11 - bit / 16 - 0.3, 106.5 * bit + 11 + bit / 16 + 0.3]
    platform_side = [1 + platform.COMM_LATENCY + platform.DAC_LOOP,
                     1 + platform.COMM_ROUND + platform.COMM_LATENCY + 2 * platform.DAC_LOOP]
    return tuple(a + b + c for a, b, c in zip(spi, air, platform_side))


def test_the_setpoint_bound_is_the_one_docs_firmware_states():
    lo, hi = setpoint_bound_cycles(BIT_RATE)
    doc = " ".join((ROOT / "docs" / "firmware.md").read_text().split())
    assert f"**frame end to the DAC** | **{lo:.1f} .. {hi:.1f} ({lo / 24.756:.1f} .. {hi / 24.756:.1f} us)**" in doc


@pytest.mark.long(8)
def test_json_run_prints_only_json_with_the_bench_keys(capsys, tmp_path):
    """12 frames at 1.28 Mbit/s, synchronised (the build of tests/system/test_system.py)."""
    out_dir = tmp_path / "o"
    assert cli.main(["system", "--packets", "12", "--json", "--out", str(out_dir)]) == 0
    out, err = capsys.readouterr()
    r = json.loads(out)                       # all of stdout is one JSON value
    assert set(r) == KEYS | {"run"}
    rate = str(BIT_RATE)
    for key in ("loop_delay_us", "dac_delay_us"):
        assert set(r[key]) == {"sync"} and set(r[key]["sync"]) == {rate}
        assert set(r[key]["sync"][rate]) == {"mean", "min", "max"}
    loop, run_ = r["loop_delay_us"]["sync"][rate], r["run"]
    assert r["jitter_us"]["sync"][rate] == loop["max"] - loop["min"]
    assert r["packets"] == run_["frames"] == 12
    # one packet per frame: a frame is lost when its packet is not taken
    assert r["packets_lost"] == 12 - run_["down_taken"]
    assert r["undetected"] == r["garbage_enables"] == 0
    # a clean line: no packet dropped either way (the uplink's false STARTs,
    # if any, counted apart), and every frame answered but frame 0, which the
    # bench finds came during the platform's start-up filler packets (before:
    # the ground counted a false START as a dropped decode, code 1, and
    # frame 0 was named without its cause)
    for counters in (run_["ground_counters"], run_["platform_counters"]):
        assert counters["ecc"] + counters["code"] + counters["crc"] == 0, counters
        assert counters["start_seen"] == counters["ok"] + counters["false_start"], counters
    assert run_["unanswered_by_design"] == [0] and sorted(map(int, run_["loop_delay_by_frame_us"])) == \
        list(range(1, 12)) and "0" in run_["dac_delay_by_frame_us"]
    # the setpoint latency within docs/firmware.md's bound, term by term
    lo, hi = setpoint_bound_cycles(BIT_RATE)
    dac = r["dac_delay_us"]["sync"][rate]
    assert lo <= dac["min"] * 24.756 and dac["max"] * 24.756 <= hi, (lo, dac, hi)
    # the loop's floor: two packets' 107 bits after START on the air
    assert loop["min"] >= 2 * 107 * 1e6 / BIT_RATE
    assert "frame" in err                     # the progress bar
    assert json.loads((out_dir / "system.json").read_text()) == {k: r[k] for k in KEYS}
    assert json.loads((out_dir / "run.json").read_text()) == run_
    assert (out_dir / "system_delays.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_bench_run_refuses_more_frames_than_its_bound():
    from mlcms.bench import system as bench

    with pytest.raises(ValueError) as e:
        bench.run(BIT_RATE, "sync", 10**9)
    assert str(e.value) == "Frame count must be an integer in 1..5000, not 1000000000"
