"""``mlcms cpt`` and ``mlcms bench cpt`` run and give what the issue asks for."""

from mlcms.bench import cpt as bench_cpt
from mlcms.cli import main


def test_mlcms_cpt_quick_writes_the_plots_and_prints_the_summary(tmp_path, capsys):
    assert main(["cpt", "--quick", "--out", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert names == {"long_stroke.png", "transient_250w.png", "quasi_static.png",
                     "efficiency_parameters.png", "min_capacitor.png"}
    assert all((tmp_path / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in names)
    out = capsys.readouterr().out
    for what in ("energy drawn", "efficiency", "minimum bus voltage", "smallest buffer capacitor"):
        assert what in out


def test_bench_cpt_quick_gives_exactly_the_issue_keys():
    result = bench_cpt.measure(quick=True)
    assert set(result) == {"efficiency_250w", "settle_us", "deadtime_drop_v", "min_capacitor_f", "ice40"}
    assert set(result["ice40"]) == {"buffer_controller", "primary_selector"}
    assert 0.93 < result["efficiency_250w"] < 0.96
    assert 50 < result["settle_us"] < 80
    assert abs(result["deadtime_drop_v"] - 55.0) < 0.1
    assert 1e-3 < result["min_capacitor_f"] < 10e-3
    for stat in result["ice40"].values():
        assert stat["lut4"] > 0 and stat["ff"] > 0
