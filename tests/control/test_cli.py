"""``mlcms control`` and ``mlcms bench control``: arguments and the bench's keys."""

import math

import pytest

from host.control import study
from mlcms.cli import main

FIGURE_KEYS = {"max_error_mrad", "jitter_us", "delay_us_mean", "phase_margin_deg", "gain_margin_db",
               "bandwidth_hz"}


@pytest.mark.parametrize("argv,message", [
    (["--seed", "-1"], "mlcms control: error: Seed must be a non-negative integer, not -1"),
    (["--seed", "x"], "mlcms control: error: argument --seed: invalid int value: 'x'"),
    (["--bogus"], "mlcms: error: unrecognized arguments: --bogus"),   # the top parser reports it
])
def test_bad_arguments_are_one_stderr_line_and_exit_2(capsys, argv, message):
    with pytest.raises(SystemExit) as e:
        main(["control", *argv])
    assert e.value.code == 2
    out, err = capsys.readouterr()
    assert out == "" and err.strip() == message


def test_out_that_is_a_file_is_refused(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("keep")
    with pytest.raises(SystemExit) as e:
        main(["control", "--out", str(f)])
    assert e.value.code == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert f.read_text() == "keep"


def test_summary_has_exactly_the_issue_keys():
    out = study.full(quick=True, rates=(1_280_000,), bandwidth=False, bers=(1e-3,), speeds=(5.0,))
    s = study.summary(out)
    assert set(s["configs"]) == {"wired", "thesis", "local_commutation", "synchronised", "both",
                                 "synchronised_spi", "both_spi"}
    assert set(s["configs"]["wired"]) == {"0"}
    for name in ("thesis", "local_commutation", "synchronised", "both", "synchronised_spi", "both_spi"):
        assert set(s["configs"][name]) == {"1280000"}
    for per in s["configs"].values():
        for fig in per.values():
            assert set(fig) == FIGURE_KEYS
            assert all(v is None or math.isfinite(v) for v in fig.values())
    assert s["thesis"]["jitter_us"]["1280000"] == 133
    assert set(s["goal_1280"]) == set(s["goal_1280_spi"])


def test_host_control_imports_neither_amaranth_nor_hdl():
    import subprocess
    import sys

    code = ("import sys, host.control.study, host.control.loop, host.control.analysis; "
            "bad = [m for m in sys.modules if m.split('.')[0] in ('amaranth', 'hdl')]; "
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
