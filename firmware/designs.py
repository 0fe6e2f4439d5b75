"""The board designs by name, each built for a board from its constraint file."""

__all__ = ["DESIGNS", "design"]

#: name -> one-line description
DESIGNS = {
    "platform": "platform FPGA: link, watchdog, three motors, DACs, CPT buffer (thesis fig. 6.12)",
    "ground": "ground FPGA: link, SPI real-time port, UART register map, CPT primary selector",
    "selftest": "board self-test: transmitter -> Pmod jumper -> receiver, LEDs and counters",
}


def design(name, clk_hz, baud=3_000_000, **options):
    """The board-independent design ``name`` (a component) for ``clk_hz``;
    ``options`` are the design's keyword parameters (a board's constraint
    file may set some, ``[options.<design>]``)."""
    if name == "platform":
        from .platform import PlatformDesign

        return PlatformDesign(clk_hz=clk_hz, **options)
    if name == "ground":
        from .ground import GroundDesign

        return GroundDesign(clk_hz=clk_hz, baud=baud, **options)
    if name == "selftest":
        from .selftest import SelfTest

        return SelfTest(clk_hz=clk_hz, baud=baud, **options)
    raise ValueError(f"Design must be one of {', '.join(map(repr, DESIGNS))}, not {name!r}")
