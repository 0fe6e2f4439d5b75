"""The motion cores at the prototype's numbers, for ``mlcms build``.

``CORES()`` yields ``(name, factory)`` pairs (the hook ``mlcms.build.cores``
looks for), on the thesis' 24.756 MHz clock.
"""

from fractions import Fraction

from .adc import AD7476AInterface
from .commutator import Commutator
from .dac import AD5754RInterface
from .multicommutator import MultiCommutator
from .quadrature import QuadratureDecoder

#: Rotary motor: 157 080 counts per revolution (40 urad), 9 pole pairs
#: (assumed, docs/motion.md): the shortest electrical period in counts.
ROTARY_COUNTS_PER_PERIOD = Fraction(157_080, 9)
#: Linear motors: 1 um counts, 30 mm electrical period (assumed).
LINEAR_COUNTS_PER_PERIOD = 30_000
#: The platform's motors, in channel order: two linear, one rotary.
PLATFORM_COUNTS_PER_PERIOD = (LINEAR_COUNTS_PER_PERIOD, LINEAR_COUNTS_PER_PERIOD,
                              ROTARY_COUNTS_PER_PERIOD)


def CORES():
    yield "motion_quadrature", lambda: QuadratureDecoder(filter_length=4)
    yield "motion_commutator_rotary", lambda: Commutator(ROTARY_COUNTS_PER_PERIOD)
    yield "motion_commutator_linear", lambda: Commutator(LINEAR_COUNTS_PER_PERIOD)
    # the three motors on one time-shared datapath (issue 11, fit in the UP5K)
    yield "motion_commutator_3ch", lambda: MultiCommutator(PLATFORM_COUNTS_PER_PERIOD)
    yield "motion_dac_ad5754r", lambda: AD5754RInterface()
    # one DC-bus conversion every 10 us (100 kS/s) on the 24.756 MHz clock
    yield "motion_adc_ad7476a", lambda: AD7476AInterface(sample_period=248)
