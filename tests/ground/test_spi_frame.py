# amaranth: UnusedElaboratable=no
"""Real-time port (SPI frame): parameters, the frame format and the SCLK
budget against the thesis' numbers, and the bench on the Verilog of the
core driving a triggered link transmitter (``docs/spi-frame.md``)."""

import pytest

from contract.payload import DOWNLINK, pack
from hdl.ground.spi_frame import SUBSTITUTE_CLEARS, SpiFrame
from host.ground import spi_frame as spec
from mlcms.toolchain import run_bench

CLK_HZ = 24_756_000          # the thesis' oscillator
BIT_RATE = 1_280_000         # the thesis' default bit rate


def spi_frame_top(clk_hz=CLK_HZ, bit_rate=BIT_RATE):
    """The core, its ``data`` connected to a triggered transmitter (bench design)."""
    from amaranth import Module
    from amaranth.lib import wiring
    from amaranth.lib.wiring import In, Out

    from hdl.link.receiver import PacketSignature
    from hdl.link.transmitter import Transmitter

    class SpiFrameTop(wiring.Component):
        cs_n: In(1, init=1)
        free: In(1)
        sclk: In(1)
        mosi: In(1)
        miso: Out(1)
        uplink: In(PacketSignature)
        link_status: In(16)
        tx: Out(1)
        trigger: Out(1)
        latch: Out(1)
        payload: Out(64)
        frames: Out(16)
        slow: Out(16)
        cut_short: Out(16)

        def elaborate(self, platform):
            m = Module()
            m.submodules.spi = spi = SpiFrame()
            m.submodules.tx = tx = Transmitter(clk_hz=clk_hz, bit_rate=bit_rate, mode="triggered")
            wiring.connect(m, spi.data, tx.data)
            wiring.connect(m, wiring.flipped(self.uplink), spi.uplink)
            m.d.comb += [
                spi.cs_n.eq(self.cs_n), spi.sclk.eq(self.sclk), spi.mosi.eq(self.mosi),
                self.miso.eq(spi.miso), spi.link_status.eq(self.link_status),
                # free-running as the ground design runs it: back to back
                spi.free.eq(self.free), tx.trigger.eq(spi.trigger | (self.free & ~tx.busy)),
                self.trigger.eq(spi.trigger),
                self.latch.eq(tx.data.ready), self.payload.eq(spi.data.payload),
                self.tx.eq(tx.tx), self.frames.eq(spi.frames), self.slow.eq(spi.slow),
                self.cut_short.eq(spi.cut_short),
            ]
            return m

    return SpiFrameTop()


@pytest.mark.parametrize("make", [lambda **k: SpiFrame(**k), lambda **k: spec.SpiFrameModel(**k)])
@pytest.mark.parametrize("kwargs, exc, message", [
    ({"counter_width": 7}, ValueError, "Counter width must be an integer in 8..64, not 7"),
    ({"counter_width": 16.0}, TypeError, "Counter width must be an integer in 8..64, not 16.0"),
    ({"counter_width": True}, TypeError, "Counter width must be an integer in 8..64, not True"),
    ({"hold_bits": 0}, ValueError, "Hold bits must be an integer in 1..32, not 0"),
    ({"hold_bits": 15.0}, TypeError, "Hold bits must be an integer in 1..32, not 15.0"),
])
def test_bad_parameters_are_rejected_with_exact_messages(make, kwargs, exc, message):
    with pytest.raises(exc) as info:
        make(**kwargs)
    assert str(info.value) == message


def test_the_substitute_clears_every_enable_and_homing_only():
    # thesis table 6.5: three 16-bit amplitudes, then enable0..2 and homing
    assert SUBSTITUTE_CLEARS == spec.SUBSTITUTE_CLEARS == 0xF << 48
    word = pack(DOWNLINK, amplitude0=-1, amplitude1=1234, amplitude2=-5, enable0=1, enable1=1,
                enable2=1, homing=1, reserved=0xABC)
    assert spec.substitute(word) == pack(DOWNLINK, amplitude0=-1, amplitude1=1234, amplitude2=-5,
                                         reserved=0xABC)


def test_frame_fields_are_where_the_document_says():
    # MISO, first bit first: uplink 63..0, age 31..0, link status 15..0
    # under slow[7:0] and cut_short[7:0] in the status word's top bytes
    word = 0x0123456789ABCDEF << 64 | 0x00000102 << 32 | 0x07 << 24 | 0x03 << 16 | 0xBEEF
    assert spec.parse_miso(word) == {"uplink": 0x0123456789ABCDEF, "age": 0x102,
                                     "link_status": 0xBEEF, "slow": 3, "cut_short": 7}
    assert spec.parse_miso(0xFEDCBA9876543210, bits=64)["uplink"] == 0xFEDCBA9876543210
    assert spec.mosi_word(0xFEDCBA9876543210) == 0xFEDCBA9876543210 << 64
    assert spec.FRAME_BITS == 128


@pytest.mark.parametrize("rate, latch", [(768_000, 516), (1_024_000, 387), (1_280_000, 310),
                                         (1_536_000, 258)])
def test_the_latch_comes_16_bit_times_after_the_trigger(rate, latch):
    # 16 bit times of 24.756 MHz cycles, rounded up: 16 * 24.756e6 / rate
    assert spec.latch_cycles(CLK_HZ, rate) == latch
    assert latch - 1 < 16 * CLK_HZ / rate <= latch


def test_the_sclk_budget_at_the_thesis_rates():
    # The figure: 64 bits in 16 bit times (12.5 us) at 1.28 Mbit/s
    # need 5.12 MHz; with the 4-cycle CS setup and the synchroniser, the
    # 64th rising edge must come (310 - 2) cycles after CS falls.
    assert 16 / BIT_RATE == pytest.approx(12.5e-6)
    assert 64 / (16 / BIT_RATE) == pytest.approx(5.12e6)
    assert spec.required_sclk_hz(CLK_HZ, BIT_RATE) == pytest.approx(63 * CLK_HZ / 304)
    assert spec.required_sclk_hz(CLK_HZ, BIT_RATE) == pytest.approx(5.1304e6, abs=100)
    assert spec.max_sclk_hz(CLK_HZ) == pytest.approx(6.189e6)
    # 1.536 Mbit/s needs exactly f_clk / 4 in the worst case: no margin
    assert spec.required_sclk_hz(CLK_HZ, 1_536_000) == pytest.approx(spec.max_sclk_hz(CLK_HZ))
    for rate in (768_000, 1_024_000, 1_280_000):
        assert spec.required_sclk_hz(CLK_HZ, rate) < spec.max_sclk_hz(CLK_HZ)
    with pytest.raises(ValueError, match="CS setup must be an integer >= 4, not 3"):
        spec.required_sclk_hz(CLK_HZ, BIT_RATE, css_cycles=3)


def test_data_connects_to_the_transmitter_and_uplink_to_the_receiver():
    from mlcms.toolchain import emit

    sig = SpiFrame().signature.members["data"].signature
    assert sig.always_valid and not sig.always_ready
    assert "module top" in emit(spi_frame_top(), "top")


@pytest.mark.long(6)
def test_spi_frame_bench_on_the_verilog(sim_name):
    run_bench("ground_spi_frame", spi_frame_top, "sim.ground.spi_frame_bench",
              key=(CLK_HZ, BIT_RATE),
              params={"clk_hz": CLK_HZ, "bit_rate": BIT_RATE,
                      "sclk_hz": [6_189_000, 6_000_000, 5_300_000], "slow_sclk_hz": 5_000_000})


def test_cores_list_the_spi_frame_and_it_lints_clean(sim_name):
    from hdl.ground.spi_cores import CORES
    from mlcms.toolchain import emit, lint

    cores = dict(CORES())
    assert set(cores) == {"ground_spi_frame"}
    text = emit(cores["ground_spi_frame"](), "ground_spi_frame")
    assert text == emit(cores["ground_spi_frame"](), "ground_spi_frame")
    ok, log = lint(text, "ground_spi_frame")
    assert ok, log[-3000:]
