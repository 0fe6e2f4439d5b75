"""cocotb bench: the buffer controller's Verilog against ``host.cpt.buffer``.

Every test compares all outputs with the model on every cycle; some also check
a property directly from the stimulus, without the model.
"""

import random

import cocotb

from host.cpt.buffer import BufferController
from sim.cpt.common import P, after_drive, core_params, edge, start

OUTPUTS = ("shorted", "fault", "fault_over", "fault_range", "fault_timeout", "errors")


def params_rate():
    """Share of cycles that carry an ADC word (``valid_rate``, default 0.25)."""
    return P.get("valid_rate", 0.25)


class Driver:
    """Drives one cycle at a time and checks the DUT against the model."""

    def __init__(self, dut):
        self.dut = dut
        self.model = BufferController(**core_params())
        self.cycle = 0
        self.trace = []

    def read(self):
        return tuple(int(getattr(self.dut, name).value) for name in OUTPUTS)

    async def begin(self):
        self.dut.adc__valid.value = 0
        self.dut.adc__payload.value = 0
        self.dut.clear.value = 0
        await start(self.dut)
        got = self.read()
        assert got == self.model.outputs().as_tuple(), f"after reset: {got}"

    async def cycle_with(self, valid=False, code=0, clear=False):
        d = self.dut
        d.adc__valid.value = int(valid)
        d.adc__payload.value = int(code)
        d.clear.value = int(clear)
        await edge(d)
        want = self.model.step(valid, code, clear).as_tuple()
        got = self.read()
        assert got == want, (f"cycle {self.cycle}: in (valid={valid}, code={code}, clear={clear}) "
                             f"out {dict(zip(OUTPUTS, got))} != model {dict(zip(OUTPUTS, want))}")
        self.trace.append((valid, code, clear, got))
        self.cycle += 1
        await after_drive(d)
        return got


@cocotb.test()
async def random_bus_matches_model(dut):
    """A noisy bus wandering over both thresholds, silences, garbage and clears."""
    drv = Driver(dut)
    await drv.begin()
    rnd = random.Random(P.get("seed", 1))
    m = drv.model
    c = m.codes
    code = (c["low"] + c["high"]) // 2
    silence = chatter = 0
    rate = float(params_rate())
    for _ in range(P.get("cycles", 20000)):
        if silence:
            silence -= 1
            await drv.cycle_with(False, code, rnd.random() < 0.002)
            continue
        r = rnd.random()
        if r < 0.0004:
            silence = rnd.randint(max(1, m.timeout - 3), m.timeout + 3)
        valid = rnd.random() < rate
        code += rnd.randint(-6, 6) + (2 if code < c["low"] - 20 else 0) - (2 if code > c["high"] + 20 else 0)
        sample = code
        if chatter:
            chatter -= 1
            valid = True
            sample = rnd.choice([c["low"] - rnd.randint(0, 3), c["high"] + rnd.randint(0, 3)])
        elif rnd.random() < 0.001:
            chatter = rnd.randint(20, 200)
        if rnd.random() < 0.003:
            sample = rnd.choice([0, (1 << m.adc_bits) - 1, c["over"] + rnd.randint(0, 5),
                                 c["min"] - 1, c["max"] + 1, rnd.randrange(1 << m.adc_bits)])
        sample = max(0, min((1 << m.adc_bits) - 1, sample))
        clear = rnd.random() < 0.004
        await drv.cycle_with(valid, sample, clear)
    shorts = sum(1 for t in drv.trace if t[3][0])
    assert 0 < shorts < len(drv.trace), "the switch never toggled: the stimulus is too weak"
    seen = [sum(1 for t in drv.trace if t[3][i]) for i in (2, 3, 4)]
    assert all(seen), f"not every fault cause was exercised (over, range, timeout: {seen})"


@cocotb.test()
async def thresholds_and_minimum_times_hold(dut):
    """A slow triangle over the band: the switch changes at the threshold codes
    only, and never sooner than min_on / min_off after the last change."""
    drv = Driver(dut)
    await drv.begin()
    m = drv.model
    c = m.codes
    lo, hi = c["low"] - 8, c["high"] + 8
    codes = list(range(lo, hi)) + list(range(hi, lo, -1))
    last_change, state = None, 1
    for _rep in range(3):
        for code in codes:
            for _ in range(3):             # a sample every third cycle
                valid = _ == 0
                out = await drv.cycle_with(valid, code)
                if out[0] != state:
                    if out[0]:
                        assert code >= c["high"], f"shorted at code {code} < {c['high']}"
                        assert last_change is None or drv.cycle - last_change >= m.min_off
                    else:
                        assert code <= c["low"], f"released at code {code} > {c['low']}"
                        assert last_change is None or drv.cycle - last_change >= m.min_on
                    state, last_change = out[0], drv.cycle
    assert last_change is not None


@cocotb.test()
async def silent_adc_trips_the_watchdog_on_the_exact_cycle(dut):
    drv = Driver(dut)
    await drv.begin()
    m = drv.model
    c = m.codes
    for _ in range(m.min_on):             # reset holds the switch on for min_on
        await drv.cycle_with(True, c["low"] - 5)
    assert drv.read()[0] == 0, "a low bus must release the switch"
    for n in range(1, m.timeout + 2):
        out = await drv.cycle_with(False, 0)
        assert out[4] == (1 if n >= m.timeout else 0), f"{n} silent cycles: timeout={out[4]}"
        if n >= m.timeout:
            assert out[0] == 1 and out[1] == 1
    # Samples again: the fault stays latched until cleared.
    for _ in range(50):
        out = await drv.cycle_with(True, c["low"] - 5)
        assert out[0] == 1 and out[4] == 1
    await drv.cycle_with(True, c["low"] - 5, clear=True)
    for _ in range(m.min_on + 4):
        out = await drv.cycle_with(True, c["low"] - 5)
    assert out[1] == 0 and out[0] == 0, "after a clear the controller resumes"


@cocotb.test()
async def over_voltage_and_garbage_words_fail_safe_and_are_counted(dut):
    drv = Driver(dut)
    await drv.begin()
    m = drv.model
    c = m.codes
    for _ in range(m.min_on):
        await drv.cycle_with(True, c["low"] - 5)
    out = await drv.cycle_with(True, c["over"])
    assert out[0] == 1 and out[2] == 1, "over-voltage must short at once"
    await drv.cycle_with(True, c["low"] - 5, clear=True)
    for bad in (0, c["min"] - 1, c["max"] + 1, (1 << m.adc_bits) - 1):
        for _ in range(m.min_on + 2):
            await drv.cycle_with(True, c["low"] - 5)
        out = await drv.cycle_with(True, bad)
        assert out[0] == 1 and out[3] == 1, f"word {bad} must trip the range fault"
        await drv.cycle_with(True, c["low"] - 5, clear=True)
    assert drv.read()[5] == 4, "every out-of-window word is counted"


@cocotb.test()
async def chatter_is_limited_by_the_minimum_times(dut):
    """Words alternating across both thresholds on every cycle: the switch
    toggles exactly every min_on (shorted) / min_off (released) cycles."""
    drv = Driver(dut)
    await drv.begin()
    m = drv.model
    c = m.codes
    changes = []
    state = drv.read()[0]
    for n in range(20 * (m.min_on + m.min_off)):
        out = await drv.cycle_with(True, c["low"] if n % 2 else c["high"])
        if out[0] != state:
            changes.append((drv.cycle, out[0]))
            state = out[0]
    assert len(changes) > 10
    for (c0, s0), (c1, _) in zip(changes[1:], changes[2:]):
        want = m.min_on if s0 else m.min_off
        assert c1 - c0 in (want, want + 1), f"held {c1 - c0} cycles in state {s0}, minimum {want}"
    assert any(c1 - c0 == (m.min_on if s0 else m.min_off)
               for (c0, s0), (c1, _) in zip(changes[1:], changes[2:])), "minimum never reached"
