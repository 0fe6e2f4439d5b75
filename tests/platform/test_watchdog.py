# amaranth: UnusedElaboratable=no
"""Platform watchdog: parameters, the timeout helper, the bench on the
Verilog, the proofs for all time with their mutants, and the documented
worst case (``docs/watchdog.md``)."""

import re
from fractions import Fraction

import pytest

from hdl.platform.watchdog import Watchdog, timeout_cycles
from host.platform.watchdog import WatchdogModel, worst_case_cycles
from host.platform.watchdog import timeout_cycles as model_timeout_cycles
from mlcms import ROOT
from mlcms.toolchain import run_bench
from sim.formal import component_ports, prove
from sim.platform.formal import MUTANTS, PROPERTIES, WatchdogProof

CLK_HZ = 24_756_000          # the thesis' oscillator (spec/system.md)
BIT_RATE = 1_280_000         # the thesis' default bit rate
# 8 packet periods of 123 bits at 1.28 Mbit/s, in 24.756 MHz cycles, from
# the thesis' numbers: 8 * 123 / 1.28e6 s = 768.75 us = 19 031.175 cycles.
SHIPPED_TIMEOUT = 19_032
SMALL = 5
SEARCH_DEPTH = 20


def test_the_default_timeout_is_eight_packet_periods_rounded_up():
    exact = Fraction(8 * 123, BIT_RATE) * CLK_HZ
    assert float(exact) == pytest.approx(19_031.175)
    assert timeout_cycles(CLK_HZ, BIT_RATE) == SHIPPED_TIMEOUT == -(-exact.numerator // exact.denominator)
    assert model_timeout_cycles(CLK_HZ, BIT_RATE) == SHIPPED_TIMEOUT
    # the four thesis rates: gateware helper and model agree
    for rate in (768_000, 1_024_000, 1_280_000, 1_536_000):
        assert timeout_cycles(CLK_HZ, rate) == model_timeout_cycles(CLK_HZ, rate)
        assert timeout_cycles(CLK_HZ, rate) >= 8 * 123 * CLK_HZ / rate


@pytest.mark.parametrize("make", [lambda **k: Watchdog(**k), lambda **k: WatchdogModel(**k)])
@pytest.mark.parametrize("kwargs, exc, message", [
    ({"timeout": 0}, ValueError, "Watchdog timeout must be an integer in 1..4294967295, not 0"),
    ({"timeout": 1 << 32}, ValueError,
     "Watchdog timeout must be an integer in 1..4294967295, not 4294967296"),
    ({"timeout": 10.0}, TypeError, "Watchdog timeout must be an integer in 1..4294967295, not 10.0"),
    ({"timeout": True}, TypeError, "Watchdog timeout must be an integer in 1..4294967295, not True"),
    ({"timeout": 10, "counter_width": 0}, ValueError,
     "Counter width must be an integer in 1..64, not 0"),
])
def test_bad_parameters_are_rejected_with_exact_messages(make, kwargs, exc, message):
    with pytest.raises(exc) as info:
        make(**kwargs)
    assert str(info.value) == message


@pytest.mark.parametrize("args, exc, message", [
    ((CLK_HZ, BIT_RATE, 0), ValueError, "Timeout packet count must be a positive integer, not 0"),
    ((CLK_HZ, BIT_RATE, 8.0), TypeError, "Timeout packet count must be a positive integer, not 8.0"),
    ((CLK_HZ, 0), ValueError, "Bit rate must be a positive integer, not 0"),
    ((1000, 2000), ValueError, "Bit rate 2000 bit/s is higher than the clock frequency 1000 Hz"),
])
def test_timeout_helper_checks_its_arguments(args, exc, message):
    for helper in (timeout_cycles, model_timeout_cycles):
        with pytest.raises(exc) as info:
            helper(*args)
        assert str(info.value) == message


def test_packet_stream_connects_from_the_receiver():
    from amaranth import Module
    from amaranth.lib import wiring

    from hdl.link.receiver import Receiver
    from mlcms.toolchain import emit

    class Top(wiring.Component):
        def __init__(self):
            super().__init__({"rx": wiring.In(1), "enable": wiring.Out(3)})

        def elaborate(self, platform):
            m = Module()
            m.submodules.rx = rx = Receiver(clk_hz=CLK_HZ, bit_rate=BIT_RATE)
            m.submodules.wd = wd = Watchdog(timeout=SHIPPED_TIMEOUT)
            wiring.connect(m, rx.packet, wd.packet)
            m.d.comb += [rx.rx.eq(self.rx), self.enable.eq(wd.enable)]
            return m

    assert "module top" in emit(Top(), "top")


def test_watchdog_bench_on_the_verilog(sim_name):
    run_bench("platform_watchdog", lambda: Watchdog(timeout=SHIPPED_TIMEOUT),
              "sim.platform.watchdog_bench", key=SHIPPED_TIMEOUT,
              params={"timeout": SHIPPED_TIMEOUT, "events": 30, "seed": 3,
                      "worst_case_cycles": SHIPPED_TIMEOUT + 1})


def test_the_documented_worst_case_is_the_shipped_figure():
    # timeout + 1 cycles from the last packet's valid cycle to zero outputs
    # (the bench measures it on the Verilog); in us at 24.756 MHz.
    assert worst_case_cycles(SHIPPED_TIMEOUT) == 19_033
    us = 19_033 / CLK_HZ * 1e6
    assert f"{us:.1f}" == "768.8"
    text = (ROOT / "docs" / "watchdog.md").read_text()
    assert re.search(r"19[ ,]?033 cycles", text), "docs/watchdog.md does not state 19 033 cycles"
    assert "768.8 us" in text


def test_the_model_trips_exactly_after_the_timeout():
    m = WatchdogModel(timeout=SMALL)
    word = (1 << 48) | 0x1234   # amplitude0 = 0x1234, enable0
    m.step(valid=True, data=word)
    seen = []
    for _ in range(SMALL + 1):
        seen.append(m.enable)
        m.step()
    assert seen == [1] * SMALL + [0]
    assert m.tripped and m.amplitude == [0, 0, 0] and m.trips == 1


def test_properties_hold_for_all_time_at_the_shipped_timeout():
    core = Watchdog(timeout=SHIPPED_TIMEOUT)
    result = prove(WatchdogProof(core), component_ports(core))
    assert result.proven, result.log
    assert result.steps == 1


def test_a_claim_one_cycle_stronger_than_built_fails():
    core = Watchdog(timeout=SMALL)
    found = prove(WatchdogProof(core, properties=["fresh_enable"], invariants=False,
                                timeout=SMALL - 1), component_ports(core), max_steps=SEARCH_DEPTH)
    assert found.status == "counterexample"


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_mutant_is_rejected(name):
    cls, prop = MUTANTS[name]
    assert prop in PROPERTIES
    small = cls(timeout=SMALL)
    found = prove(WatchdogProof(small, properties=[prop], invariants=False),
                  component_ports(small), max_steps=SEARCH_DEPTH)
    assert found.status == "counterexample", found.log
    shipped = cls(timeout=SHIPPED_TIMEOUT)
    assert not prove(WatchdogProof(shipped), component_ports(shipped)).proven


def test_cores_list_the_watchdog_at_the_thesis_numbers_and_it_lints_clean(sim_name):
    from hdl.platform.cores import CORES
    from mlcms.toolchain import emit, lint

    cores = dict(CORES())
    assert set(cores) == {"platform_watchdog"}
    core = cores["platform_watchdog"]()
    assert core.timeout == SHIPPED_TIMEOUT
    text = emit(core, "platform_watchdog")
    assert text == emit(cores["platform_watchdog"](), "platform_watchdog")
    ok, log = lint(text, "platform_watchdog")
    assert ok, log[-3000:]
