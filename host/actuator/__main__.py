"""``python -m host.actuator``: the convergence study of the winding rule
(:func:`host.actuator.reference.convergence_table`; exact magpylib field,
a few minutes)."""

from .reference import convergence_table

for direction, order, err in convergence_table():
    print(f"{direction:<20} {order:>3}  {err:.2e}")
