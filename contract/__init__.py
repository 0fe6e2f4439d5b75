"""Contracts that gateware (``hdl``, ``firmware``) and host code (``host``,
``mlcms``) share: written once, importing neither side.

- :mod:`contract.checks`: the one parameter-check policy of every core and
  model (``TypeError`` for a wrong type, ``ValueError`` for a value out of
  range, exact messages).
"""
