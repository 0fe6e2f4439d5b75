import argparse

from mlcms.bench import actuator as bench
from mlcms.commands import actuator as command


def test_actuator_command_parses_its_options():
    p = argparse.ArgumentParser()
    command.add_arguments(p)
    args = p.parse_args(["--quick", "--out", "somewhere"])
    assert args.quick and args.out == "somewhere"
    assert callable(command.run)


def test_benchmark_documents_exactly_the_issue_keys():
    keys = ["peak_force_error_pct", "rms_force_error_pct", "peak_torque_error_nm",
            "model_peak_force_error_pct", "model_rms_force_error_pct",
            "model_peak_torque_error_nm", "commutation_us_median", "batch_poses_per_s",
            "table_build_s", "table_build_workers", "cross_coupling_pct", "max_condition_number"]
    import inspect

    src = inspect.getsource(bench.measure)
    assert [k for k in keys if f'"{k}"' in src] == keys
    assert src.count('": round(') == len(keys) - 1  # the worker count is an int
    doc = " ".join(bench.__doc__.split())
    assert all(f"``{k}``" in doc for k in keys)
