"""Link timing shared by the FPGA designs (``firmware/``) and the host models.

Neither side re-types these numbers: ``firmware/platform.py`` builds its
packet timer with them, ``host/control`` times the study's loop with them.
"""

#: Bits of the downlink packet still to come when the platform's packet timer
#: starts the uplink (``hdl/link/timer.py``, model ``host/link/timer.py``). 15,
#: not the 16 of START: the uplink's late latch then falls one bit time after
#: the downlink packet is valid (the receiver presents it 4 cycles after its
#: last bit, and decides a bit half a bit after it begins), so the enables and
#: the watchdog bit it sends are the ones that packet made; with 16 the latch
#: fell 1-3 cycles before the packet was valid and they lagged one packet
#: (found by the platform bench).
UPLINK_LEAD = 15
