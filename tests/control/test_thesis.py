"""The thesis' experiments of ch. 6.3 on the model, each against the thesis' number.

Each test states its tolerance. Where the model does not reproduce a thesis
number, the test pins the gap that docs/control.md reports (so that a change
of the model that moves it is seen), and says so.
"""

import numpy as np
import pytest

from host.control import analysis, study
from host.control import linktiming as lt
from host.control.loop import packet_loss


@pytest.mark.parametrize("rate", [768_000, 1_024_000, 1_280_000])
def test_jitter_is_table_6_3_within_20_percent(thesis_runs, rate):
    # jitter = max - min of the loss-free added delay over the move (thesis' definition)
    assert thesis_runs[rate].jitter_us == pytest.approx(study.THESIS_JITTER_US[rate], rel=0.20)


def test_jitter_at_1536_is_a_third_below_table_6_3(thesis_runs):
    # GAP (docs/control.md): the model gives one packet period plus the clock
    # drift (100 us); the thesis measured 154 us, more than its 1.280 Mbit/s value
    ratio = thesis_runs[1_536_000].jitter_us / study.THESIS_JITTER_US[1_536_000]
    assert 0.55 < ratio < 0.75


def test_jitter_is_about_one_packet_period(thesis_runs):
    # the two free-running links share the packet period, so the sum of the two
    # waits takes two values a packet period apart (plus the DAC grid and drift)
    for rate, r in thesis_runs.items():
        tp = lt.packet_period(rate) * 1e6
        assert tp < r.jitter_us < tp + 25


@pytest.mark.parametrize("rate", lt.RATES)
def test_mean_delay_is_just_below_table_6_2(thesis_runs, rate):
    # eq. 6.4 counts the whole packet per link; the late latch saves 16 bits of
    # it, the DAC and decoder add a few us: 0.85..1.0 of table 6.2
    assert 0.85 < thesis_runs[rate].delay_us_mean / study.THESIS_DELAY_ESTIMATE_US[rate] < 1.0


def test_mean_delay_at_1536_is_below_the_measured_270_us(thesis_runs):
    # GAP: 229 us against the measured 270 us (ADC/DAC conversions and the
    # acquisition during START of the thesis' boards are not in this link)
    assert 215 < thesis_runs[1_536_000].delay_us_mean < 245


@pytest.mark.parametrize("rate", [768_000, 1_280_000, 1_536_000])
def test_delay_read_from_the_frf_phase_is_the_delay_per_sample(wired_frf, rate):
    # fig. 6.6: the delay from the phase of the wireless FRF against the wired one
    f, Hw, _ = wired_frf
    f, H, tr = study.frf("thesis", rate)
    d, _ = analysis.delay_from_phase(f, H, Hw, fmax=500)
    per_sample = np.nanmean(tr.after(study.SETTLE).delay)
    assert d == pytest.approx(per_sample, abs=20e-6)


@pytest.mark.parametrize("rate", lt.RATES)
def test_two_lost_packets_leave_the_thesis_gain_margin(thesis_runs, rate):
    # fig. 6.9: about 10 dB with two packets lost (tolerance 2.5 dB); peak
    # sensitivity "approaching 6 dB" (model: below it)
    two = thesis_runs[rate].two_losses
    assert two["gain_margin_db"] == pytest.approx(study.THESIS_TWO_LOSSES["gain_margin_db"], abs=2.5)
    assert two["peak_sensitivity_db"] < 6.0


def test_two_lost_packets_cost_far_less_phase_than_the_thesis_saw(thesis_runs):
    # GAP: the thesis reads about 30 deg; two packet periods at the 30 Hz
    # crossover cost only 360 f_c 2 T_p (2-3.5 deg) here
    for rate, r in thesis_runs.items():
        drop = r.margins["phase_margin_deg"] - r.two_losses["phase_margin_deg"]
        assert drop == pytest.approx(360 * 30.0 * 2 * lt.packet_period(rate), abs=0.6)
        assert r.two_losses["phase_margin_deg"] > 36.0


def test_chattering_lines_are_fig_6_11(thesis_runs):
    # fig. 6.11: strongest at 2.4 kHz (10.4 - 8.0), next at 3.2 kHz (8 - 2 x 2.4);
    # tolerance 50 Hz, the thesis' rounding to 0.1 kHz
    r = thesis_runs[1_280_000]
    f, a = analysis.spectrum(r.trace.error, r.trace.fs)
    band = (f > 1000) & (f < 4000)
    fb, ab = f[band], a[band]
    first = fb[np.argmax(ab)]
    rest = np.abs(fb - first) > 100
    second = fb[rest][np.argmax(ab[rest])]
    assert first == pytest.approx(2400, abs=50)
    assert second == pytest.approx(3200, abs=50)


def test_max_error_ordering_is_table_6_4(thesis_runs, wired_run):
    # table 6.4: every wireless rate worse than wired, 1.536 Mbit/s (large loss) the worst
    e = {rate: r.max_error_mrad for rate, r in thesis_runs.items()}
    assert min(e.values()) > wired_run.max_error_mrad
    assert max(e, key=e.get) == 1_536_000


def test_max_error_of_the_assumed_move_is_twice_table_6_4(thesis_runs, wired_run):
    # GAP: the assumed move (no feedforward) gives 4.5 mrad wired against the
    # thesis' 2.04; the wireless excess is 0.1-0.3 mrad against the thesis' 0.5-3.5
    assert 2.0 < wired_run.max_error_mrad / study.THESIS_MAX_ERROR_MRAD[0] < 2.5
    for rate, r in thesis_runs.items():
        excess = r.max_error_mrad - wired_run.max_error_mrad
        assert 0 < excess < study.THESIS_MAX_ERROR_MRAD[rate] - study.THESIS_MAX_ERROR_MRAD[0]


def test_instability_is_rarer_than_the_thesis_estimate(thesis_runs):
    # the thesis' method (n losses in a row = n packet periods of delay, independent
    # losses): it found once every 1e19 s in the worst case; here far rarer
    for rate, r in thesis_runs.items():
        cfg = study.config("thesis", rate)
        n, interval = study.instability_interval(cfg, study.Plant(), study.controller_for(cfg, study.Plant()),
                                                 r.trace.delays, packet_loss(cfg.bit_error_rate, 0))
        assert n > 10 and interval > study.THESIS_INSTABILITY_S


def test_both_cures_meet_the_goal_at_1280(both_1280, wired_run):
    # issue 8's goal, measured: within 10 % of wired, no line above the floor
    assert both_1280.max_error_mrad <= 1.10 * wired_run.max_error_mrad
    f, a, lines, strongest = study.spectrum_lines(both_1280.trace, study.thesis_lines(1_280_000))
    assert strongest["above_floor_db"] < analysis.LINE_THRESHOLD_DB
    # what jitter is left: the platform's two free-running grids, the time-shared
    # commutator's 330-cycle round and the DAC's 158 cycles (19.7 us together)
    assert both_1280.jitter_us < (330 + 158) / lt.CLK_HZ * 1e6


def test_synchronising_removes_the_chattering(thesis_runs, both_1280, wired_run):
    # RMS of the error above 500 Hz: the thesis' configuration chatters; with both
    # cures and no loss it is the wired loop's (encoder quantisation) level, and
    # what remains with the assumed 1 % loss is the lost packets' stale samples
    chat = analysis.rms_above(thesis_runs[1_280_000].trace.error, 8000.0)
    cured = analysis.rms_above(both_1280.trace.error, 8000.0)
    wired = analysis.rms_above(wired_run.trace.error, 8000.0)
    lossless = study.evaluate("both", 1_280_000, ber=0.0, bandwidth=False)
    assert chat > 2 * cured
    assert analysis.rms_above(lossless.trace.error, 8000.0) == pytest.approx(wired, rel=0.2)
