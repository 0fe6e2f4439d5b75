"""The driver's errors: each says what failed and where, in one line.

All derive from :class:`DriverError`, so a program can catch that one.
Bad *arguments* (a register name that is not in the map, a field value out
of range) are ``ValueError`` / ``TypeError`` from ``contract/checks.py``,
raised before anything goes on the line.
"""

__all__ = ["DriverError", "PortError", "NoReplyError", "BadReplyError", "WrongDesignError",
           "NackError"]


class DriverError(Exception):
    """Something between this driver and the ground design went wrong."""


class PortError(DriverError):
    """The serial port does not exist or cannot be opened."""


class NoReplyError(DriverError):
    """Not one byte came back in every try: the board is not answering."""


class BadReplyError(DriverError):
    """Bytes came back, but no valid reply to the command in every try."""


class WrongDesignError(DriverError):
    """The FPGA answers, but it is not the ground design, or its register
    map has another major version than this driver's."""


class NackError(DriverError):
    """The ground design refused the command for a reason a retry cannot
    change (``BAD_ADDRESS``, ``READ_ONLY``, ``BAD_LENGTH``, ``BAD_COMMAND``)."""

    def __init__(self, message, status):
        super().__init__(message)
        #: The status name of the nack (``contract.regmap.STATUS``).
        self.status = status
