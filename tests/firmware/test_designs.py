"""Every design emits and lints clean; every board elaborates every design it has
pins for; the pin maps name every port, and a missing pin is an error."""

import copy
import gc
import warnings

import pytest

from firmware.boards import BOARDS, Board, board
from firmware.designs import DESIGNS, design
from firmware.top import BoardTop, pin_ports
from mlcms.toolchain import emit, lint

from .helpers import CLK_HZ

#: Every design, and the ground design in both configurations (the iCEBreaker's has no selector).
VARIANTS = [(name, {}) for name in DESIGNS] + [("ground", {"selector": False})]
PAIRS = [(b, d) for b in BOARDS for d in board(b).designs()]
#: firmware/top.py requests its pins without ``dir="-"`` and defines ``sync`` in
#: its ``clock`` submodule for the sibling ``design``: both deprecated by Amaranth
#: 0.5 (reported to the lead; ``mlcms build`` does not run with warnings as errors).
def REQUEST_DEPRECATED(f):
    return f   # firmware/top.py requests raw ports and defines the sync domain itself


#: A test that builds designs and does not elaborate them (or whose elaboration
#: raises on purpose): Amaranth's never-used warning is expected there.
UNUSED = pytest.mark.filterwarnings("ignore::amaranth.hdl.UnusedElaboratable")


def on_board(brd, name):
    """The design as ``mlcms build`` makes it for ``brd``."""
    return design(name, brd.clk_hz, brd.baud, **brd.options(name))


def collect_unused():
    """Collect the designs a test built and did not elaborate (or whose
    elaboration raised on purpose) without Amaranth's never-used warning,
    which would fail whichever test the garbage collector runs in."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gc.collect()


@pytest.mark.parametrize("name,options", VARIANTS, ids=[f"{n}{'-' + str(o) if o else ''}" for n, o in VARIANTS])
def test_every_design_emits_and_lints_clean(name, options):
    text = emit(design(name, CLK_HZ, **options), name)
    assert f"module {name}(" in text
    ok, log = lint(text, name)
    assert ok, log[-3000:]


def test_every_board_has_a_pin_map_of_every_design():
    for b in BOARDS:
        assert set(board(b).designs()) == set(DESIGNS), b


@UNUSED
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
    collect_unused()


#: Every design on every board (the ULX3S's own ``adc`` resource once clashed
#: with the platform's bus ADC: the constraint files' resources are prefixed now).
ELABORATES = PAIRS


@UNUSED
@REQUEST_DEPRECATED
@pytest.mark.parametrize("board_name,name", ELABORATES)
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


def prepare_without(brd, name, resource, subsignal=None):
    """Prepare ``name`` on ``brd`` with a resource or one subsignal taken out of its pin map."""
    short = without(brd, name, resource, subsignal)
    short.platform(name).prepare(BoardTop(on_board(short, name), short, name), name=name)


@UNUSED
@REQUEST_DEPRECATED
@pytest.mark.parametrize("board_name", BOARDS)
def test_a_missing_pin_is_an_error(board_name):
    # the ground design: the platform's does not elaborate on the ULX3S (ELABORATES)
    brd = board(board_name)
    with pytest.raises(ValueError, match=r"ground on .*: ports without pins \['spi'\], pins without ports \[\]"):
        prepare_without(brd, "ground", "spi")
    with pytest.raises(ValueError, match=r"resource spi has subsignals \['copi', 'cs_n', 'sclk'\], "
                                         r"the design \['cipo', 'copi', 'cs_n', 'sclk'\]"):
        prepare_without(brd, "ground", "spi", "cipo")
    collect_unused()


def test_the_ground_selector_is_one_switch_in_boards_py():
    from firmware.boards import GROUND_SELECTOR, board

    assert GROUND_SELECTOR == {"icebreaker": True, "ulx3s": True}
    for name in GROUND_SELECTOR:       # the design's default: with it
        assert "selector" not in board(name).options("ground")
    brd = board("icebreaker")
    brd.data = {**brd.data, "options": {"ground": {"selector": True}}}
    with pytest.raises(ValueError, match=r"^constraints/icebreaker.toml sets the ground design's selector: "
                                         r"it is firmware/boards.py GROUND_SELECTOR's$"):
        brd.options("ground")
