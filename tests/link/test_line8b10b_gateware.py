"""The gateware 8b10b coder, exhaustively, against the IEEE groups and the model."""

from amaranth import Module
from amaranth.sim import Simulator

from hdl.link.line8b10b import Decoder, Encoder
from host.link import line8b10b as model

from .test_codes import IEEE_CODE_GROUPS, IEEE_K_GROUPS


def _simulate(bench):
    m = Module()
    m.submodules.enc = enc = Encoder()
    m.submodules.dec = dec = Decoder()
    sim = Simulator(m)

    async def run(ctx):
        await bench(ctx, enc, dec)
    sim.add_testbench(run)
    sim.run()


def test_gateware_encoder_matches_ieee_groups_and_model_for_every_byte():
    ieee = {(o, rd): int(g[rd].replace(" ", ""), 2)
            for o, *g in IEEE_CODE_GROUPS.values() for rd in (0, 1)}

    async def bench(ctx, enc, dec):
        for rd in (0, 1):
            for byte in range(256):
                ctx.set(enc.data, byte)
                ctx.set(enc.rd_in, rd)
                code, rd_after = ctx.get(enc.code), ctx.get(enc.rd_out)
                assert (code, rd_after) == model.encode_symbol(byte, rd), (byte, rd)
                if (byte, rd) in ieee:
                    assert code == ieee[(byte, rd)], (byte, rd)
    _simulate(bench)


def test_gateware_decoder_accepts_exactly_the_valid_data_groups():
    k_groups = {int(g.replace(" ", ""), 2) for g in IEEE_K_GROUPS}

    async def bench(ctx, enc, dec):
        accepted = 0
        for rd in (0, 1):
            for code in range(1024):
                ctx.set(dec.code, code)
                ctx.set(dec.rd_in, rd)
                got = (ctx.get(dec.data), ctx.get(dec.rd_out)) if ctx.get(dec.valid) else None
                assert got == model.decode_symbol(code, rd), (bin(code), rd)
                if rd == 0 and code in k_groups:
                    assert got is None
                accepted += got is not None
        assert accepted == 512
    _simulate(bench)
