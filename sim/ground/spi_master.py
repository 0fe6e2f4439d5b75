"""A small SPI master for the benches, with exact pin timing and a pin log.

cocotbext-spi 0.5.0 is installed but does not import under cocotb 2.1
(``cocotb.clock.BaseClock`` is gone), and it cannot stop a frame early, stall
it or toggle SCLK with CS_n high; this master can. Every pin change is logged
with its time, so a bench can tell which level each clock edge sampled
(:meth:`SpiMaster.sampled`) and feed a cycle model with it. Changes are kept
at least :data:`GUARD_PS` away from every rising clock edge, so that no
sample is a race.
"""

from cocotb.triggers import Timer
from cocotb.utils import get_sim_time

__all__ = ["GUARD_PS", "SpiMaster"]

#: No pin changes closer than this to a rising clock edge.
GUARD_PS = 200


class SpiMaster:
    """Mode 0 (CPOL = 0, CPHA = 0) or mode 3, MSB first.

    Parameters
    ----------
    dut : cocotb handle with ``cs_n``, ``sclk``, ``mosi``, ``miso``
    clk_period_ps : int, ps
        The DUT's clock period (its rising edges at multiples of it).
    cpol : int
        Idle level of SCLK (0: mode 0; 1: mode 3, which samples on the
        same rising edges).
    """

    def __init__(self, dut, clk_period_ps, cpol=0):
        self.dut = dut
        self.period = int(clk_period_ps)
        self.cpol = int(cpol)
        self.log = {"cs_n": [(0, 1)], "sclk": [(0, self.cpol)], "mosi": [(0, 0)]}
        dut.cs_n.value = 1
        dut.sclk.value = self.cpol
        dut.mosi.value = 0

    async def set_mode(self, cpol):
        """Change the idle level of SCLK (between frames, CS_n high)."""
        self.cpol = int(cpol)
        await self._at(self.now() + 1)
        self._set("sclk", self.cpol)

    def _set(self, pin, value):
        getattr(self.dut, pin).value = int(value)
        self.log[pin].append((get_sim_time("ps"), int(value)))

    def off_edge(self, t):
        """``t`` moved (later) out of the guard band around a rising clock edge."""
        r = t % self.period
        if r < GUARD_PS:
            return t + GUARD_PS - r
        if r > self.period - GUARD_PS:
            return t + self.period - r + GUARD_PS
        return t

    async def _at(self, t):
        t = self.off_edge(int(t))
        now = get_sim_time("ps")
        if t > now:
            await Timer(t - now, unit="ps")
        return get_sim_time("ps")

    def now(self):
        return get_sim_time("ps")

    async def frame(self, word, bits, sclk_hz, css_ps=None, csh_ps=None, end_after=None,
                    stall_after=None, stall_ps=0):
        """One frame: shift ``word`` (``bits`` bits, MSB first) out on MOSI.

        Parameters
        ----------
        sclk_hz : float, Hz
        css_ps, csh_ps : int, ps
            CS_n falling to the first SCLK rising edge; the last falling
            edge to CS_n rising. Default: one SCLK period each.
        end_after : int, optional
            Raise CS_n after this many bits (a cut-short frame).
        stall_after, stall_ps : int
            Hold SCLK low for ``stall_ps`` more after this many bits.

        Returns
        -------
        dict
            ``miso`` (the bits sampled, first most significant), ``bits``
            (how many), ``cs_fall``, ``rises`` (times of the SCLK rising
            edges, ps), ``cs_rise``.
        """
        half = round(1e12 / sclk_hz / 2)
        css = 2 * half if css_ps is None else css_ps
        csh = 2 * half if csh_ps is None else csh_ps
        n = bits if end_after is None else min(bits, end_after)
        t = await self._at(self.now() + 1)
        cs_fall = t
        self._set("cs_n", 0)
        self._set("mosi", word >> (bits - 1) & 1)
        if self.cpol:
            t = await self._at(t + css - half)
            self._set("sclk", 0)
        rise = cs_fall + css
        miso, rises = 0, []
        for k in range(n):
            t = await self._at(rise)
            rises.append(t)
            self._set("sclk", 1)
            miso = miso << 1 | int(self.dut.miso.value)
            t = await self._at(t + half)
            if k + 1 < n or not self.cpol:    # mode 3 ends with SCLK high
                self._set("sclk", 0)
            if k + 1 < bits:
                self._set("mosi", word >> (bits - 2 - k) & 1)
            rise = t + half
            if stall_after is not None and k + 1 == stall_after:
                rise += stall_ps
        t = await self._at(t + csh)
        self._set("cs_n", 1)
        return {"miso": miso, "bits": n, "cs_fall": cs_fall, "rises": rises, "cs_rise": t}

    async def garbage(self, until_ps, rng, step_ps=(30_000, 90_000)):
        """Toggle SCLK and MOSI at random with CS_n high, until ``until_ps``."""
        while True:
            t = self.now() + rng.randint(*step_ps)
            if t >= until_ps:
                break
            t = await self._at(t)
            self._set(rng.choice(("sclk", "mosi")), rng.getrandbits(1))
        self._set("sclk", self.cpol)

    def sampled(self, pin, edge_times):
        """The level of ``pin`` at each time in ``edge_times`` (ascending)."""
        changes = self.log[pin]
        out, i, level = [], 0, changes[0][1]
        for t in edge_times:
            while i < len(changes) and changes[i][0] < t:
                level = changes[i][1]
                i += 1
            out.append(level)
        return out
