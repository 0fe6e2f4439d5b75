"""The ground design's register file over a UART (``docs/regmap.md``).

Every register, field, reset value and port comes from ``contract/regmap.rdl``
through :func:`contract.regmap.regmap`; the frame format from the constants
of :mod:`contract.regmap`. The behaviour is modelled by
``host/ground/regfile.py`` and compared in ``sim/ground/regfile_bench.py``.
"""

from amaranth import Array, Cat, Const, Module, Mux, Signal, Value, signed, unsigned
from amaranth.lib import crc, data, memory, wiring
from amaranth.lib.wiring import In, Out

from contract import payload
from contract import regmap as rm
from contract.checks import check_int

from .uart import UARTReceiver, UARTTransmitter, check_uart_parameters

__all__ = ["RegisterFile", "COUNTERS", "port_shape", "downlink_payload", "check_timeout"]

#: The register file's own counters: :data:`contract.regmap.COUNTERS`.
COUNTERS = rm.COUNTERS


def _field_shape(f):
    return signed(f.width) if f.signed else unsigned(f.width)


def port_shape(register, fields):
    """The shape of a register's port: one field at bit 0 is its own shape,
    several are a ``StructLayout`` by field name (packed, in bit order)."""
    if len(fields) == 1 and fields[0].offset == 0:
        return _field_shape(fields[0])
    return data.StructLayout({f.name: _field_shape(f) for f in fields})


def _port_fields(register):
    """The fields that are a port: every field of a writable register (an
    output), the ``hw=w`` fields of a read-only one (an input)."""
    if register.writable:
        return list(register.fields)
    return [f for f in register.fields if f.hw == "w"]


def _field_values(port, register, fields):
    """``[(field, value)]`` of a port."""
    if len(fields) == 1 and fields[0].offset == 0:
        return [(fields[0], port)]
    return [(f, getattr(port, f.name)) for f in fields]


def check_timeout(timeout):
    return check_int(timeout, "Frame timeout", minimum=1)


class RegisterFile(wiring.Component):
    """The register map as ports, read and written by framed commands over a UART.

    A command frame is ``SYNC CMD ADDR COUNT [DATA] CRC`` (``docs/regmap.md``,
    byte by byte); each is answered by one reply frame, an ack (status 0)
    or a nack with an error code. The writes of a command go into staging
    registers as the bytes arrive and take effect together, in one clock
    cycle, only after its CRC and every check passed; a frame with any error
    changes nothing. A read copies its registers into a reply buffer in
    consecutive cycles once the command is checked, so a burst (the uplink
    block) is one snapshot, not bytes from different times.

    Parameters
    ----------
    clk_hz : int, Hz
    baud : int, bit/s
        UART rate (3 Mbaud on the thesis' 24.756 MHz: ``hdl/ground/cores.py``).
    timeout : int, cycles, optional
        A frame whose next byte does not come within this time is cut short
        (nack ``SHORT``) and the receiver hunts for SYNC again. Default 1 ms.

    Attributes
    ----------
    rx : In(1)
        UART line from the host (asynchronous).
    tx : Out(1)
        UART line to the host.
    <register> : Out(port_shape(...))
        Each writable register (``sw=rw`` or ``w``): its fields, reset to the
        map's reset values; a ``singlepulse`` field is high for one cycle.
    <register>_written : Out(1)
        Registers with a ``swmod`` field: one cycle when a command wrote it,
        the cycle its new value appears.
    <register> : In(port_shape(...))
        Each read-only register with ``hw=w`` fields: the design's value,
        read when a command reads it.
    """

    def __init__(self, *, clk_hz, baud, timeout=None):
        check_uart_parameters(clk_hz, baud)
        self.clk_hz, self.baud = clk_hz, baud
        self.timeout = check_timeout(clk_hz // 1000 if timeout is None else timeout)
        self.map = rm.regmap()
        members = {"rx": In(1, init=1), "tx": Out(1, init=1)}
        for r in self.map:
            fields = _port_fields(r)
            if r.writable:
                shape = port_shape(r, fields)
                init = {f.name: f.decode(r.reset) if not f.singlepulse else 0 for f in fields}
                if not isinstance(shape, data.StructLayout):
                    init = next(iter(init.values()))
                members[r.name] = Out(shape, init=init)
                if any(f.swmod for f in fields):
                    members[f"{r.name}_written"] = Out(1)
            elif fields:
                members[r.name] = In(port_shape(r, fields))
            elif any(f.counter for f in r.fields) and r.name not in COUNTERS:
                raise ValueError(f"Register {r.name} is a register file counter this core does not keep")
        super().__init__(members)

    def elaborate(self, platform):
        m = Module()
        regs = self.map.registers
        nreg = len(regs)
        m.submodules.uart_rx = urx = UARTReceiver(clk_hz=self.clk_hz, baud=self.baud)
        m.submodules.uart_tx = utx = UARTTransmitter(clk_hz=self.clk_hz, baud=self.baud)
        m.d.comb += [urx.rx.eq(self.rx), self.tx.eq(utx.tx)]
        m.submodules.rx_crc = rx_crc = crc.catalog.CRC16_IBM_3740(data_width=8).create()
        m.submodules.tx_crc = tx_crc = crc.catalog.CRC16_IBM_3740(data_width=8).create()

        got, byte = urx.data.valid, urx.data.payload

        # ---- registers: committed values (the output ports), staging, read words
        staging, committed_word, touched, written = {}, {}, {}, {}
        read_word = {}
        for r in regs:
            word = Signal(32, name=f"{r.name}_word")
            read_word[r.index] = word
            if r.writable:
                port = getattr(self, r.name)
                values = _field_values(port, r, list(r.fields))
                staging[r.index] = Signal(32, init=r.reset & ~sum(f.mask for f in r.fields if f.singlepulse),
                                          name=f"{r.name}_staging")
                cw = Signal(32, name=f"{r.name}_committed")
                for f, v in values:
                    if not f.singlepulse:
                        m.d.comb += cw[f.offset:f.offset + f.width].eq(v)
                committed_word[r.index] = cw
                m.d.comb += word.eq(cw & r.read_mask)
                touched[r.index] = Signal(name=f"{r.name}_touched")
                if any(f.swmod for f in r.fields):
                    written[r.index] = getattr(self, f"{r.name}_written")
            elif _port_fields(r):
                for f, v in _field_values(getattr(self, r.name), r, _port_fields(r)):
                    m.d.comb += word[f.offset:f.offset + f.width].eq(v)
            elif r.name in COUNTERS:
                pass    # below
            else:
                m.d.comb += word.eq(r.reset)

        # The protocol's own counters live in block RAM (free on the UP5K),
        # at consecutive addresses as in the map, with one incrementer: an
        # event (at most one per cycle, and never in two consecutive
        # cycles: each needs a byte or the frame timeout) reads its counter
        # and writes it back plus one in the next cycle. The read of a
        # reply takes them from a second read port (the reply pipeline
        # below). The UART's framing count is the UART's own register.
        framing = "uart_framing" in self.map and COUNTERS.get("uart_framing") == "framing"
        if framing:
            m.d.comb += read_word[self.map["uart_framing"].index].eq(urx.framing_errors)
        banked = [self.map[name] for name, event in COUNTERS.items()
                  if name in self.map and event != "framing"]
        bank_base = banked[0].index if banked else 0
        if [r.index for r in banked] != list(range(bank_base, bank_base + len(banked))):
            raise ValueError("The register file's counters must be at consecutive addresses")
        slot = {COUNTERS[r.name]: k for k, r in enumerate(banked)}
        bank_width = max((r.fields[0].width for r in banked), default=1)
        # (at least 16 deep: Yosys then maps it to block RAM, not flip-flops)
        m.submodules.counters = bank = memory.Memory(shape=bank_width, depth=max(16, len(banked)), init=[])
        bank_wr = bank.write_port()
        bank_rmw = bank.read_port(transparent_for=(bank_wr,))
        bank_copy = bank.read_port(transparent_for=(bank_wr,))
        event, event_slot = Signal(), Signal(range(max(2, len(banked))))
        pending, pending_slot = Signal(), Signal.like(event_slot)
        # after reset the bank is cleared, one counter per cycle (long
        # before the first byte can be in)
        clearing, clear_slot = Signal(init=1), Signal(range(len(banked) + 1))
        m.d.comb += [bank_rmw.addr.eq(event_slot), bank_rmw.en.eq(event)]
        m.d.sync += [pending.eq(event), pending_slot.eq(event_slot)]
        with m.If(clearing):
            m.d.comb += [bank_wr.addr.eq(clear_slot), bank_wr.data.eq(0), bank_wr.en.eq(1)]
            m.d.sync += clear_slot.eq(clear_slot + 1)
            with m.If(clear_slot == len(banked) - 1):
                m.d.sync += clearing.eq(0)
        with m.Else():
            m.d.comb += [bank_wr.addr.eq(pending_slot), bank_wr.data.eq(bank_rmw.data + 1),
                         bank_wr.en.eq(pending)]

        def count(event_name):
            if event_name in slot:
                m.d.comb += [event.eq(1), event_slot.eq(slot[event_name])]

        # ---- receive: parse a frame
        cmd, addr, cnt = Signal(8), Signal(8), Signal(8)
        left = Signal(range(4 * 255 + 1))      # data bytes still to come
        widx = Signal(8)                       # word of the burst being received
        shift = Signal(24)
        nbyte = Signal(2)
        ro_seen = Signal()
        quiet = Signal(range(self.timeout + 1))
        op = cmd[:4]
        is_write = (op == rm.WRITE) & ~cmd[7]
        # the pending reply: one frame checked, waiting for the reply engine
        p_valid = Signal()
        p_cmd, p_addr, p_cnt, p_status = Signal(8), Signal(8), Signal(8), Signal(8)

        m.d.comb += rx_crc.data.eq(byte)
        windex = Signal(9)                     # register the received word goes to
        m.d.comb += windex.eq(addr + widx)
        commit, restore = Signal(), Signal()
        finish = Signal()                      # a frame ends (checked or cut short)
        status = Signal(8)

        with m.If(got):
            m.d.sync += quiet.eq(0)
        with m.Elif(quiet != self.timeout):
            m.d.sync += quiet.eq(quiet + 1)

        short = Signal()
        m.d.comb += short.eq(~got & (quiet == self.timeout))

        def cut_short():
            # no byte for the frame timeout: nack SHORT, hunt again
            with m.Elif(short):
                m.d.comb += [status.eq(rm.STATUS["SHORT"]), finish.eq(1)]
                m.next = "HUNT"

        with m.FSM(name="rx_fsm"):
            with m.State("HUNT"):
                with m.If(got):
                    with m.If(byte == rm.SYNC):
                        m.d.comb += rx_crc.start.eq(1)
                        m.d.sync += [cmd.eq(0), addr.eq(0), cnt.eq(0), widx.eq(0), nbyte.eq(0),
                                     ro_seen.eq(0)]
                        m.d.sync += [t.eq(0) for t in touched.values()]
                        m.next = "CMD"
                    with m.Else():
                        count("garbage")
            with m.State("CMD"):
                with m.If(got):
                    m.d.comb += rx_crc.valid.eq(1)
                    m.d.sync += cmd.eq(byte)
                    m.next = "ADDR"
                cut_short()
            with m.State("ADDR"):
                with m.If(got):
                    m.d.comb += rx_crc.valid.eq(1)
                    m.d.sync += addr.eq(byte)
                    m.next = "COUNT"
                cut_short()
            with m.State("COUNT"):
                with m.If(got):
                    m.d.comb += rx_crc.valid.eq(1)
                    m.d.sync += [cnt.eq(byte), left.eq(byte << 2)]
                    with m.If(is_write & (byte != 0)):
                        m.next = "DATA"
                    with m.Else():
                        m.next = "CRC_HI"
                cut_short()
            with m.State("DATA"):
                with m.If(got):
                    m.d.comb += rx_crc.valid.eq(1)
                    m.d.sync += [shift.eq(Cat(byte, shift[:16])), nbyte.eq(nbyte + 1),
                                 left.eq(left - 1)]
                    with m.If(nbyte == 3):
                        word = Cat(byte, shift)       # big-endian: the first byte is bits 31..24
                        m.d.sync += widx.eq(widx + 1)
                        with m.Switch(windex):
                            for r in regs:
                                with m.Case(r.index):
                                    if r.writable:
                                        # only the field bits (the rest would be
                                        # flip-flops that nothing reads)
                                        fmask = sum(f.mask for f in r.fields)
                                        m.d.sync += [staging[r.index].eq(word & fmask),
                                                     touched[r.index].eq(1)]
                                    else:
                                        m.d.sync += ro_seen.eq(1)
                    with m.If(left == 1):
                        m.next = "CRC_HI"
                cut_short()
            with m.State("CRC_HI"):
                with m.If(got):
                    m.d.comb += rx_crc.valid.eq(1)
                    m.next = "CRC_LO"
                cut_short()
            with m.State("CRC_LO"):
                with m.If(got):
                    m.d.comb += rx_crc.valid.eq(1)
                    m.next = "CHECK"
                cut_short()
            with m.State("CHECK"):
                # the CRC register has taken the last byte: it holds the residue
                with m.If(~rx_crc.match_detected):
                    m.d.comb += status.eq(rm.STATUS["BAD_CRC"])
                with m.Elif(cmd[7] | ((op != rm.READ) & (op != rm.WRITE))):
                    m.d.comb += status.eq(rm.STATUS["BAD_COMMAND"])
                with m.Elif((cnt == 0) | (cnt > rm.MAX_BURST)):
                    m.d.comb += status.eq(rm.STATUS["BAD_LENGTH"])
                with m.Elif(addr + cnt > nreg):
                    m.d.comb += status.eq(rm.STATUS["BAD_ADDRESS"])
                with m.Elif(is_write & ro_seen):
                    m.d.comb += status.eq(rm.STATUS["READ_ONLY"])
                with m.Else():
                    m.d.comb += status.eq(rm.STATUS["OK"])
                m.d.comb += finish.eq(1)
                m.next = "HUNT"

        # The commit (or restore) takes effect in the cycle after the frame
        # ends, from flip-flops: the checks (adders, comparators, the CRC)
        # and the enable that fans out to every staging register are then
        # not one path. Nothing else touches the staging registers in that
        # cycle (the next data byte is a whole frame away).
        commit_now, restore_now = Signal(), Signal()
        m.d.sync += [commit.eq(commit_now), restore.eq(restore_now)]
        with m.If(finish):
            with m.If(p_valid):
                count("overrun")
                m.d.comb += restore_now.eq(1)
            with m.Else():
                m.d.sync += [p_valid.eq(1), p_cmd.eq(cmd), p_addr.eq(addr), p_cnt.eq(cnt),
                             p_status.eq(status)]
                with m.Switch(status):
                    for name, code in rm.STATUS.items():
                        with m.Case(code):
                            count(name)
                m.d.comb += commit_now.eq((status == rm.STATUS["OK"]) & is_write)
                m.d.comb += restore_now.eq(~commit_now)

        # ---- commit or restore: every write of a command in one cycle, or none
        for r in regs:
            if not r.writable:
                continue
            port, st = getattr(self, r.name), staging[r.index]
            pulses = sum(f.mask for f in r.fields if f.singlepulse)
            for f, v in _field_values(port, r, list(r.fields)):
                if f.singlepulse:
                    m.d.sync += v.eq(commit & st[f.offset])
                else:
                    with m.If(commit):
                        m.d.sync += v.eq(st[f.offset:f.offset + f.width])
            with m.If(commit):
                m.d.sync += st.eq(st & ~pulses)
            with m.Elif(restore):
                m.d.sync += st.eq(committed_word[r.index])
            if r.index in written:
                m.d.sync += written[r.index].eq(commit & touched[r.index])

        # ---- reply
        m.submodules.buffer = buf = memory.Memory(shape=32, depth=rm.MAX_BURST, init=[])
        wr, rd = buf.write_port(), buf.read_port()
        r_cmd, r_addr, r_cnt, r_status = Signal(8), Signal(8), Signal(8), Signal(8)
        r_read = Signal()
        i = Signal(range(rm.MAX_BURST + 1))
        out_word = Signal(32)
        nout = Signal(2)
        index = Signal(9)
        selected = Signal(32)
        m.d.comb += index.eq(r_addr + i)
        # a mux tree on the index bits (a Switch of one case per register
        # synthesised to an AND-OR of decoded indices, larger)
        table = [read_word[k] if k in read_word and regs[k] not in banked else Const(0, 32)
                 for k in range(1 << (nreg - 1).bit_length())]
        m.d.comb += selected.eq(Array(table)[index[:(nreg - 1).bit_length()]])
        # the copy is one cycle behind the index: the word (or the counter,
        # from the bank's read port) of index i is written in the next cycle
        copy_en, copy_at, copy_bank = Signal(), Signal.like(i), Signal()
        copy_word = Signal(32)
        m.d.comb += [bank_copy.addr.eq(index - bank_base), rd.addr.eq(i),
                     wr.addr.eq(copy_at), wr.en.eq(copy_en),
                     wr.data.eq(Mux(copy_bank, bank_copy.data, copy_word))]
        m.d.sync += [copy_at.eq(i), copy_word.eq(selected), copy_en.eq(0),
                     copy_bank.eq((index >= bank_base) & (index < bank_base + len(banked)))]
        tx_data = utx.data
        accepted = tx_data.valid & tx_data.ready
        m.d.comb += tx_crc.data.eq(tx_data.payload)

        with m.FSM(name="tx_fsm"):
            with m.State("IDLE"):
                with m.If(p_valid):
                    m.d.sync += [p_valid.eq(0), r_cmd.eq(p_cmd), r_addr.eq(p_addr), r_cnt.eq(p_cnt),
                                 r_status.eq(p_status), i.eq(0),
                                 r_read.eq((p_status == rm.STATUS["OK"]) & (p_cmd[:4] == rm.READ))]
                    m.next = "COPY"
            with m.State("COPY"):
                with m.If(r_read & (i != r_cnt)):
                    m.d.sync += [copy_en.eq(1), i.eq(i + 1)]
                with m.Else():
                    m.d.sync += i.eq(0)
                    m.next = "SYNC"
            header = [("SYNC", Const(rm.SYNC, 8), "CMD"), ("CMD", r_cmd | rm.REPLY, "ADDR"),
                      ("ADDR", r_addr, "COUNT"), ("COUNT", r_cnt, "STATUS")]
            for state, value, after in header:
                with m.State(state):
                    m.d.comb += [tx_data.valid.eq(1), tx_data.payload.eq(value)]
                    if state == "SYNC":
                        m.d.comb += tx_crc.start.eq(1)
                    else:
                        m.d.comb += tx_crc.valid.eq(accepted)
                    with m.If(accepted):
                        m.next = after
            with m.State("STATUS"):
                m.d.comb += [tx_data.valid.eq(1), tx_data.payload.eq(r_status),
                             tx_crc.valid.eq(accepted)]
                with m.If(accepted):
                    with m.If(r_read):
                        m.next = "LOAD"
                    with m.Else():
                        m.next = "CRC_HI"
            with m.State("LOAD"):
                m.next = "FETCH"       # the buffer's read port answers one cycle later
            with m.State("FETCH"):
                m.d.sync += [out_word.eq(rd.data), nout.eq(0)]
                m.next = "DATA"
            with m.State("DATA"):
                m.d.comb += [tx_data.valid.eq(1), tx_data.payload.eq(out_word[24:]),
                             tx_crc.valid.eq(accepted)]
                with m.If(accepted):
                    m.d.sync += [out_word.eq(out_word << 8), nout.eq(nout + 1)]
                    with m.If(nout == 3):
                        m.d.sync += i.eq(i + 1)
                        with m.If(i + 1 == r_cnt):
                            m.next = "CRC_HI"
                        with m.Else():
                            m.next = "LOAD"
            with m.State("CRC_HI"):
                m.d.comb += [tx_data.valid.eq(1), tx_data.payload.eq(tx_crc.crc[8:])]
                with m.If(accepted):
                    m.next = "CRC_LO"
            with m.State("CRC_LO"):
                m.d.comb += [tx_data.valid.eq(1), tx_data.payload.eq(tx_crc.crc[:8])]
                with m.If(accepted):
                    m.next = "IDLE"
        return m


def downlink_payload(regfile):
    """The 64-bit downlink payload (``contract.payload.DOWNLINK``) of a
    :class:`RegisterFile`'s downlink registers, as an Amaranth value: each
    payload field from the register field of the same name."""
    fields = {}
    for r in regfile.map.downlink_block:
        for f, v in _field_values(getattr(regfile, r.name), r, list(r.fields)):
            fields[f.name] = v
    parts = []
    for name, offset, width, _ in payload.fields(payload.DOWNLINK):
        parts.append(Value.cast(fields[name])[:width] if name in fields else Const(0, width))
    return Cat(*parts)
