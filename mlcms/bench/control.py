"""``mlcms bench control``: the closed-loop wireless motion-control figures (issue 8).

``configs[name][rate]`` = ``{max_error_mrad, jitter_us, delay_us_mean,
phase_margin_deg, gain_margin_db, bandwidth_hz}`` for ``wired`` (rate
``"0"``), ``thesis`` (free-running, commutation at the controller),
``local_commutation``, ``synchronised`` and ``both`` (synchronised with
the ideal controller port: output 20 us after the sample, latched 1 us
later), and ``synchronised_spi`` and ``both_spi`` (the same on the ground
design's SPI port as built: each output goes out in the next sample's SPI
frame, the uplink is timed off the downlink), rates as strings in bit/s
(0.768, 1.024, 1.280, 1.536 Mbit/s):

``max_error_mrad``
    Largest ``|reference - position read|`` over the assumed move (the
    controller's error signal, as in the thesis' fig. 6.10).
``jitter_us``
    Max minus min of the added closed-loop delay per sample, packets not
    lost (table 6.3's definition).
``delay_us_mean``
    Its mean.
``phase_margin_deg``, ``gain_margin_db``
    Of the thesis' PID (tuned on the wired loop) on this loop.
``bandwidth_hz``
    Highest crossover the same PID structure reaches on this loop with
    46 deg and 15 dB held.

Beside them: ``packet_rate`` (both cures, controller at the packet rate;
``packet_rate_spi``: the same on the SPI port as built),
``both_uplink_timed_off_downlink`` (both cures, ideal port, the uplink started
when the downlink has ``contract.link.UPLINK_LEAD`` (15) bits to go, as
``firmware/platform.py`` does),
``two_losses``, ``frf_delay_us``, ``chattering_lines``, ``chatter_rms_urad``
(error RMS above 500 Hz; ``_lossless``: at 1.28 Mbit/s with no loss), ``instability``,
``best_rate_by_ber``, ``max_error_vs_speed_mrad``, ``goal_1280`` (issue 8's
goal, ``both``), ``goal_1280_spi`` (the same for ``both_spi``) and the
thesis' values (``thesis``). ``--quick``: the same keys, coarser bandwidth
bisection and fewer sweep points.
"""


def measure(quick):
    from host.control import study
    from mlcms.progress import bar

    with bar(study.FULL_STEPS, "bench control", unit="step") as progress:
        def step(what):
            progress.set_postfix_str(what, refresh=False)
            progress.update(1)
        out = study.full(quick=quick, progress=step)
    return study.summary(out)
