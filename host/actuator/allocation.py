"""Current allocation: from a wanted wrench to the ampere-turns of every coil.

* :func:`pseudo_inverse` is the thesis' commutation law, eq. 2.34: the
  currents of least 2-norm, i.e. least total dissipation (eq. 2.37).
* :func:`min_max` is the outlook of ch. 8.7.4 made concrete: the currents that
  give the same wrench with the smallest largest coil current, a linear
  program (``scipy.optimize.linprog``, HiGHS) in ``(i, t)``:
  minimise ``t`` subject to ``K i = w`` and ``-t <= i_k <= t``.
"""

from dataclasses import dataclass

import numpy as np

from contract.checks import check_int, check_real

__all__ = ["pseudo_inverse", "min_max", "CoilElectrical", "SOLID", "LITZ"]


def pseudo_inverse(K, wrench):
    """Ampere-turns ``K^T (K K^T)^-1 w`` (n,) (eq. 2.34).

    Raises
    ------
    numpy.linalg.LinAlgError
        If ``K K^T`` is singular (the pose is not controllable).
    """
    K = np.asarray(K, float)
    return K.T @ np.linalg.solve(K @ K.T, np.asarray(wrench, float))


def min_max(K, wrench):
    """Ampere-turns (n,) of least peak magnitude that realise ``wrench`` exactly.

    Only coils with a non-zero column take part; the others get zero.

    Raises
    ------
    RuntimeError
        If the linear program finds no solution.
    """
    from scipy.optimize import linprog

    K = np.asarray(K, float)
    act = np.flatnonzero(np.abs(K).max(axis=0) > 0)
    Ka = K[:, act]
    n = len(act)
    c = np.zeros(n + 1)
    c[-1] = 1.0
    eye = np.eye(n)
    A_ub = np.block([[eye, -np.ones((n, 1))], [-eye, -np.ones((n, 1))]])
    b_ub = np.zeros(2 * n)
    A_eq = np.hstack([Ka, np.zeros((6, 1))])
    # Scale rows so that forces (N) and torques (N m) weigh alike in the solver.
    scale = 1.0 / np.maximum(np.abs(Ka).max(axis=1), 1e-12)
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq * scale[:, None],
                  b_eq=np.asarray(wrench, float) * scale,
                  bounds=[(None, None)] * n + [(0, None)], method="highs")
    if res.status != 0:
        raise RuntimeError(f"min-max allocation failed: {res.message}")
    i = np.zeros(K.shape[1])
    i[act] = res.x[:n]
    return i


@dataclass(frozen=True)
class CoilElectrical:
    """Electrical data of one coil (system.md).

    Parameters
    ----------
    turns : int
    resistance : float, ohm (at 20 C)
    inductance : float, H
    """

    turns: int = 684
    resistance: float = 4.4
    inductance: float = 8.1e-3

    def __post_init__(self):
        check_int(self.turns, "Turns", minimum=1)
        check_real(self.resistance, "Resistance", minimum=0, above=True)
        check_real(self.inductance, "Inductance", minimum=0, above=True)

    def current(self, ampere_turns):
        """Coil current, A."""
        return np.asarray(ampere_turns, float) / self.turns

    def dissipation(self, ampere_turns):
        """Copper loss per coil ``i_at^2 R / N^2`` (eq. 2.37), W."""
        return np.asarray(ampere_turns, float) ** 2 * self.resistance / self.turns ** 2


#: Solid-wire coil of the prototype (684 turns, 4.4 ohm, 8.1 mH).
SOLID = CoilElectrical(684, 4.4, 8.1e-3)
#: Litz-wire coil of the prototype (240 turns, 1.0 ohm, 1.0 mH).
LITZ = CoilElectrical(240, 1.0, 1.0e-3)
