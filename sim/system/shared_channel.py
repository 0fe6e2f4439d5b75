"""One radio channel shared by two transmitters, as one receiver hears it: FM capture.

Two systems in one room on one frequency: both ground designs transmit all
the time (``radio.tx_en`` is 1 and the line alternates between packets,
``docs/link.md``), so their carriers always overlap. An FSK receiver (the
thesis' ML2724, a limiting FM discriminator) does not add two co-channel
carriers: it follows the stronger one once it is stronger by the capture
ratio (a few dB), and the weaker one is suppressed. Which one a platform
hears depends on where it is against the two grounds' directional antennas
(the thesis, ch. 6.1: high-gain antennas one or two metres apart), and it
changes as the platform moves.

This model is that and only that: the platform's ``radio__rx`` follows, after
``delay_ps``, the line of the transmitter that has *captured* it, its own
ground's or the other's, by a schedule of capture windows (the other one
captures for ``other_ps`` in every ``period_ps``, from ``phase_ps``). A
switch of capture mid-packet splices two bit streams into one packet, as a
discriminator does when the stronger carrier changes (the link's own checks
drop it). What it does not model: the comparable-strength case (neither
captures, noise; the single-pair :class:`sim.system.channel.Channel` has
bit errors and garbage for that), and the thesis' full-duplex interference
(figure 6.5: a pair's own uplink raising the downlink's loss).

Every change is written at an odd picosecond (no clock edge samples a race),
as in :class:`sim.system.channel.Channel`; :attr:`switches` counts the
captures.
"""

import cocotb
from cocotb.triggers import Timer
from cocotb.utils import get_sim_time

from contract.checks import check_int

__all__ = ["CaptureChannel"]


def _odd(t):
    t = int(t)
    return t if t % 2 else t + 1


class CaptureChannel:
    """The downlink one platform hears from two grounds on one frequency.

    Parameters
    ----------
    own, other : cocotb handles
        The ``radio__tx`` of this platform's ground and of the other pair's.
    rx : cocotb handle
        This platform's ``radio__rx``.
    period_ps, other_ps, phase_ps : int, ps
        The other ground captures the receiver for ``other_ps`` of every
        ``period_ps``, the first time at ``phase_ps`` (absolute); ``other_ps``
        0: never (one pair alone in the room).
    delay_ps : int, ps
        Transceiver latency and flight, both transmitters.

    Attributes
    ----------
    captured : 0 or 1
        Whose line the receiver follows now (0: its own ground's).
    windows : list of (int, int)
        The other ground's capture windows so far (start, end), ps.
    """

    def __init__(self, own, other, rx, *, period_ps, other_ps, phase_ps=0, delay_ps=1_001):
        self.sources = (own, other)
        self.rx = rx
        self.period_ps = check_int(period_ps, "Capture period", minimum=1)
        self.other_ps = check_int(other_ps, "Capture time of the other transmitter", minimum=0,
                                  maximum=self.period_ps)
        self.phase_ps = check_int(phase_ps, "Capture phase", minimum=0)
        self.delay_ps = check_int(delay_ps, "Channel delay", minimum=0)
        self.levels = [0, 0]
        self.captured = 0
        self.windows = []
        self._last = [0, 0]
        rx.value = 0

    def start(self):
        for i in (0, 1):
            cocotb.start_soon(self._edges(i))
        if self.other_ps:
            cocotb.start_soon(self._capture())
        return self

    def _out(self):
        self.rx.value = int(self.levels[self.captured])

    async def _edges(self, i):
        src = self.sources[i]
        while True:
            await src.value_change
            v = int(src.value)
            t = max(_odd(get_sim_time("ps") + self.delay_ps), self._last[i] + 2)
            self._last[i] = t
            cocotb.start_soon(self._apply(i, t, v))

    async def _apply(self, i, t, v):
        await Timer(t - get_sim_time("ps"), unit="ps")
        self.levels[i] = v
        self._out()

    async def _capture(self):
        k = 0
        while True:
            t = _odd(self.phase_ps + k * self.period_ps)
            k += 1
            await Timer(max(2, t - get_sim_time("ps")), unit="ps")
            start = get_sim_time("ps")
            self.captured = 1
            self._out()
            await Timer(2 * (self.other_ps // 2), unit="ps")
            self.captured = 0
            self._out()
            self.windows.append((start, get_sim_time("ps")))
