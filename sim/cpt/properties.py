"""Properties of the selector's outputs, checked on traces alone (no model)."""


def _mask(bits):
    return bits & -bits == bits


def check_break_before_make(trace, dead_time, mode_lead):
    """Check a list of per-cycle ``(enable, mode)`` bit masks.

    * at most one enable and at most one mode set in any cycle;
    * an enabled coil is in power-transfer mode;
    * from one enable falling to any enable rising: at least ``dead_time`` cycles;
    * a coil's mode rises at least ``mode_lead`` cycles before its enable and
      falls at least ``mode_lead`` cycles after it.

    Returns the number of enables that fell (hand-overs begun).
    """
    last_fall = None
    mode_rise = {}
    enable_fall = {}
    prev_en, prev_mode = 0, 0
    handovers = 0
    for c, (en, mode) in enumerate(trace):
        assert _mask(en), f"cycle {c}: two enables at once ({en:#x})"
        assert _mask(mode), f"cycle {c}: two coils in power-transfer mode ({mode:#x})"
        assert en & ~mode == 0, f"cycle {c}: enable {en:#x} outside mode {mode:#x}"
        rose_m = mode & ~prev_mode
        fell_m = prev_mode & ~mode
        rose_e = en & ~prev_en
        fell_e = prev_en & ~en
        if rose_m:
            mode_rise[rose_m] = c
        if fell_e:
            last_fall = c
            enable_fall[fell_e] = c
            handovers += 1
        if fell_m and fell_m in enable_fall:
            assert c - enable_fall[fell_m] >= mode_lead, \
                f"cycle {c}: mode fell {c - enable_fall[fell_m]} cycles after the enable"
        if rose_e:
            if last_fall is not None:
                assert c - last_fall >= dead_time, \
                    f"cycle {c}: enable {rose_e:#x} rose {c - last_fall} cycles after a fall"
            assert c - mode_rise.get(rose_e, -10 ** 9) >= mode_lead, \
                f"cycle {c}: enable rose {c - mode_rise.get(rose_e)} cycles after its mode"
        prev_en, prev_mode = en, mode
    return handovers
