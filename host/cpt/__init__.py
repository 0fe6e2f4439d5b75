"""Contactless power transfer models (thesis ch. 3, 7.5).

- :mod:`host.cpt.circuit`: steady state of the series-series circuit (eqs. 3.1-3.19).
- :mod:`host.cpt.transient`: square-wave transient (eqs. 3.20-3.30), scipy.
- :mod:`host.cpt.bus`: the platform's buffered DC bus with rectifier and loads.
- :mod:`host.cpt.selector`: bit-exact model of the primary selector core.
- :mod:`host.cpt.buffer`: bit-exact model of the buffer controller core.
- :mod:`host.cpt.scenario`: the long-stroke study of ch. 7.5.3.
- :mod:`host.cpt.figures`: the thesis figures as plain data (``mlcms cpt`` and
  ``mlcms bench cpt`` plot and report them; the plots are in
  :mod:`mlcms.plots.cpt`).
"""
