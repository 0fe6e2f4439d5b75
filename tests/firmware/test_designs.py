"""Every design emits and lints clean; every board elaborates every design it has
pins for; the pin maps name every port, and a missing pin is an error."""

import copy

import pytest

from firmware.boards import BOARDS, Board, board
from firmware.designs import DESIGNS, design
from firmware.top import BoardTop, pin_ports
from mlcms.toolchain import emit, lint

from .helpers import CLK_HZ

#: Every design, and the ground design in both configurations (the iCEBreaker's has no selector).
VARIANTS = [(name, {}) for name in DESIGNS] + [("ground", {"selector": False})]
PAIRS = [(b, d) for b in BOARDS for d in board(b).designs()]


def on_board(brd, name):
    return design(name, brd.clk_hz, brd.baud, **brd.options(name))


@pytest.mark.parametrize("name,options", VARIANTS, ids=[f"{n}{'-' + str(o) if o else ''}" for n, o in VARIANTS])
def test_every_design_emits_and_lints_clean(name, options):
    text = emit(design(name, CLK_HZ, **options), name)
    assert f"module {name}(" in text
    ok, log = lint(text, name)
    assert ok, log[-3000:]


def test_every_board_has_a_pin_map_of_every_design():
    for b in BOARDS:
        assert set(board(b).designs()) == set(DESIGNS), b


@pytest.mark.parametrize("board_name,name", PAIRS)
def test_the_pin_map_names_every_port_of_the_design(board_name, name):
    brd = board(board_name)
    ports = pin_ports(on_board(brd, name))
    pins = brd.pins(name)
    assert set(ports) == set(pins)
    for res, subs in ports.items():
        assert set(subs) == set(pins[res]), res
        for sub, (flow, _) in subs.items():
            want = "o" if flow.name == "Out" else "i"
            assert pins[res][sub][3] == want, f"{board_name} {name} {res}.{sub}: direction"


@pytest.mark.parametrize("board_name,name", PAIRS)
def test_every_design_elaborates_on_every_board(board_name, name):
    brd = board(board_name)
    plan = brd.platform(name).prepare(BoardTop(on_board(brd, name), brd, name), name=name)
    files = plan.files
    assert any(f.endswith(".il") or f.endswith(".v") for f in files), sorted(files)


def without(brd, name, resource, subsignal=None):
    data = copy.deepcopy(brd.data)
    spec = data["designs"][name]
    if subsignal is None:
        del spec[resource]
    else:
        del spec[resource]["pins"][subsignal]
    return Board(brd.name, data)


@pytest.mark.parametrize("board_name", BOARDS)
def test_a_missing_pin_is_an_error(board_name):
    brd = board(board_name)
    short = without(brd, "platform", "adc")
    top = BoardTop(on_board(short, "platform"), short, "platform")
    with pytest.raises(ValueError, match=r"ports without pins \['adc'\]"):
        short.platform("platform").prepare(top, name="platform")
    short = without(brd, "platform", "dac", "sdin1")
    top = BoardTop(on_board(short, "platform"), short, "platform")
    with pytest.raises(ValueError, match=r"resource dac has subsignals \['ldac_n', 'sclk', 'sdin0', 'sync_n'\]"):
        short.platform("platform").prepare(top, name="platform")
