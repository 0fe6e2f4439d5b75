"""``mlcms bench actuator``: look-up-table commutation of the planar actuator.

Keys (see ``docs/actuator.md`` for definitions):

* ``peak_force_error_pct``, ``rms_force_error_pct``, ``peak_torque_error_nm``:
  realised wrench (table currents applied to the direct model) against the
  commanded 50 N in x, y and z with zero torque, over the 200 x 80 mm
  workspace at airgaps from 1 to 2 mm (quick: a coarser grid, 1 and 2 mm).
* ``commutation_us_median``: one call of the table commutation for the 99
  coils (pose -> K -> pseudo-inverse), median over many calls of the thread's
  CPU time on one core (the wall clock also counts the other engineers'
  processes on this shared machine; ``mlcms actuator`` reports both).
* ``batch_poses_per_s``: the batch commutation over many poses.
* ``table_build_s``: building the table set used above from the cached field
  grid, on two processes.
* ``cross_coupling_pct``: 0.1 mm step in x (ch. 7.4.3), peak change of the
  y/z controller forces over that of x.
* ``max_condition_number``: of the direct ``K`` over the workspace at 1 mm.
"""

from .. import BUILD
from ..progress import bar


def measure(quick):
    from host.actuator.study import Study

    s = Study(quick=quick, cache_dir=BUILD / "actuator" / "cache",
              progress=lambda total, desc: bar(total, desc, enabled=not quick))
    st = s.settings
    import os

    tab = s.tables("production", rebuild=True, workers=min(2, os.cpu_count() or 1))
    acc = s.accuracy(tab, st.sweep_step if not quick else st.map_step, st.airgaps)
    step = s.step_response(tab)
    cond = s.condition(st.sweep_step if not quick else st.map_step, st.nominal)
    return {
        "peak_force_error_pct": round(acc["peak_force_error_pct"], 3),
        "rms_force_error_pct": round(acc["rms_force_error_pct"], 3),
        "peak_torque_error_nm": round(acc["peak_torque_error_nm"], 4),
        "commutation_us_median": round(s.timing(tab, st.timing_calls)[0], 1),
        "batch_poses_per_s": round(s.batch_rate(tab, st.batch_poses), 0),
        "table_build_s": round(tab.build_s, 2),
        "cross_coupling_pct": round(step["metrics"]["cross_coupling_pct"], 3),
        "max_condition_number": round(cond["max"], 2),
    }
