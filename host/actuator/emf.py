"""Back-EMF of the coils (thesis ch. 2.3) and the flux linkage it comes from.

With ``N`` turns per coil the back-EMF vector is ``E^T = v^T K N``
(eq. 2.49), where ``v = (vx, vy, vz, wx, wy, wz)`` is the platform's
velocity and angular velocity (world axes, angular about the centre of mass)
and ``K`` the coupling matrix at the pose. ``E`` is the voltage the moving
array induces in each coil, counted in the direction of positive current, so
that ``i . E`` is the mechanical power the coils deliver.
"""

import numpy as np

__all__ = ["back_emf"]


def back_emf(K, velocity, turns):
    """Back-EMF per coil (n,), V, for ``velocity`` (6,) in m/s and rad/s.

    ``turns`` is a scalar or one number per coil.
    """
    return (np.asarray(velocity, float) @ np.asarray(K, float)) * np.asarray(turns, float)
