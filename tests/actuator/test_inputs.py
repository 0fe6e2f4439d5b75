"""Bad input to the actuator models and commands: the exact error, nothing else.

Constructors follow ``contract/checks.py`` (TypeError for a wrong type,
ValueError out of range, ``"<What> must be <rule>, not <value!r>"``); the
commands print one line on stderr and exit 2 before any work, and write
nothing. ``docs/testing.md`` has the table of these cases.
"""

import math

import pytest

from host.actuator import (CoilArray, CoilElectrical, FieldGrid, Filaments, Geometry, GridSpec,
                           MagnetArray, Platform, Simulation, TableSpec, ThermalNetwork,
                           build_tables)
from host.actuator.reference import ReferenceField
from host.actuator.study import Study, untilted_K
from mlcms.bench import AREAS
from mlcms.cli import main

V, T = ValueError, TypeError

CASES = [
    # geometry
    (lambda: MagnetArray(pole_pitch=0), V, "Pole pitch must be a positive number, not 0"),
    (lambda: MagnetArray(pole_pitch="40 mm"), T, "Pole pitch must be a positive number, not '40 mm'"),
    (lambda: MagnetArray(height=math.nan), V, "Magnet height must be a positive number, not nan"),
    (lambda: MagnetArray(remanence=True), T, "Remanence must be a positive number, not True"),
    (lambda: MagnetArray(halbach_width=0.05), V,
     "Halbach magnet width must be less than the pole pitch 0.04, not 0.05"),
    (lambda: MagnetArray(poles=(10,)), T, "Poles must be a pair of integers of at least 2, not (10,)"),
    (lambda: MagnetArray(poles=(10, 1)), V, "Poles must be a pair of integers of at least 2, not (10, 1)"),
    (lambda: MagnetArray(poles=(10.0, 10)), T,
     "Poles must be a pair of integers of at least 2, not (10.0, 10)"),
    (lambda: CoilArray(counts=(0, 9)), V, "Coil counts must be a pair of positive integers, not (0, 9)"),
    (lambda: CoilArray(counts=[11, 9]), T, "Coil counts must be a pair of positive integers, not [11, 9]"),
    (lambda: CoilArray(bundle_width=0.03), V,
     "Coil bundle width must be less than half the outer diameter 0.051, not 0.03"),
    (lambda: CoilArray(pitch=-0.05), V, "Coil pitch must be a positive number, not -0.05"),
    (lambda: CoilArray(cover=-1e-4), V, "Coil cover must be a non-negative number, not -0.0001"),
    (lambda: CoilArray(cover=math.inf), V, "Coil cover must be a non-negative number, not inf"),
    (lambda: Filaments(segments=12), V, "Segments per loop must be a positive multiple of 8, not 12"),
    (lambda: Filaments(segments=48.0), T, "Segments per loop must be a positive multiple of 8, not 48.0"),
    (lambda: Filaments(radial=0), V, "Radial filament count must be a positive integer, not 0"),
    (lambda: Filaments(axial=True), T, "Axial filament count must be a positive integer, not True"),
    (lambda: Filaments(rule="simpson"), V,
     "Filament rule must be one of 'gauss', 'midpoint', not 'simpson'"),
    (lambda: Platform(mass=-1), V, "Platform mass must be a positive number, not -1"),
    (lambda: Platform(inertia=(0.2, 0.2)), T, "Inertia must be three positive numbers, not (0.2, 0.2)"),
    (lambda: Platform(inertia=(0.2, 0.2, 0)), V, "Inertia must be a positive number, not 0"),
    (lambda: Platform(com_height=math.nan), V, "Centre of mass height must be a finite number, not nan"),
    (lambda: Geometry(magnets=None), T, "Geometry magnets must be a MagnetArray, not None"),
    # field grid
    (lambda: GridSpec(spacing_xy=0), V, "Grid spacing in x-y must be a positive number, not 0"),
    (lambda: GridSpec(spacing_z="1"), T, "Grid spacing in z must be a positive number, not '1'"),
    (lambda: GridSpec(reach=-0.1), V, "Grid reach must be a positive number, not -0.1"),
    (lambda: GridSpec(airgap_range=(0.002, 0.001)), V,
     "Airgap range must be 0 < low < high around the nominal airgap, not (0.002, 0.001)"),
    (lambda: GridSpec(airgap_range=(0.0005, 0.003), nominal_airgap=0.004), V,
     "Airgap range must be 0 < low < high around the nominal airgap, not (0.0005, 0.003)"),
    (lambda: GridSpec(airgap_range=0.001), T,
     "Airgap range must be 0 < low < high around the nominal airgap, not 0.001"),
    (lambda: FieldGrid("prototype"), T, "Geometry must be a Geometry, not 'prototype'"),
    (lambda: FieldGrid(Geometry(), spec={"spacing_xy": 0.001}), T,
     "Grid spec must be a GridSpec, not {'spacing_xy': 0.001}"),
    (lambda: ReferenceField(Geometry(), ()), V,
     "Reference airgaps must be at least one airgap, not ()"),
    (lambda: ReferenceField(Geometry(), (0.001, -0.001)), V,
     "Reference airgap must be a positive number, not -0.001"),
    # tables
    (lambda: TableSpec(spacing=-1), V, "Table spacing must be a positive number, not -1"),
    (lambda: TableSpec(spacing=None), T, "Table spacing must be a positive number, not None"),
    (lambda: TableSpec(depth_out=0), V, "Table depth outside must be a positive number, not 0"),
    (lambda: TableSpec(layers=0), V, "Table layers must be a positive integer, not 0"),
    (lambda: TableSpec(layers=2.5), T, "Table layers must be a positive integer, not 2.5"),
    (lambda: TableSpec(gain_airgaps=1), V, "Gain airgap count must be an integer >= 2, not 1"),
    (lambda: TableSpec(gain_stride=0), V, "Gain stride must be a positive integer, not 0"),
    (lambda: TableSpec(layers=3, layer_range=(0.002, 0.001)), V,
     "Layer range must be 0 < low < high, not (0.002, 0.001)"),
    (lambda: TableSpec(layer_range=[0.001, 0.002]), T,
     "Layer range must be a pair of numbers, not [0.001, 0.002]"),
    (lambda: build_tables(None, spec="fine"), T, "Table spec must be a TableSpec, not 'fine'"),
    # coils, thermal
    (lambda: CoilElectrical(turns=0), V, "Turns must be a positive integer, not 0"),
    (lambda: CoilElectrical(turns=684.0), T, "Turns must be a positive integer, not 684.0"),
    (lambda: CoilElectrical(resistance=0), V, "Resistance must be a positive number, not 0"),
    (lambda: CoilElectrical(inductance=math.nan), V, "Inductance must be a positive number, not nan"),
    (lambda: ThermalNetwork(k_c=0), V, "Thermal parameter k_c must be a positive number, not 0"),
    (lambda: ThermalNetwork(h_wc="water"), T,
     "Thermal parameter h_wc must be a positive number, not 'water'"),
    (lambda: ThermalNetwork(T_amb=-300), V, "Ambient temperature must be a number >= -273.15, not -300"),
    (lambda: ThermalNetwork().solve(-1.0), V, "Power must be a non-negative number, not -1.0"),
    (lambda: ThermalNetwork().solve(10.0, lateral=1), T, "Lateral must be True or False, not 1"),
    # study
    (lambda: Study(quick=1), T, "Quick must be True or False, not 1"),
    (lambda: untilted_K(None, (0, 0, 0.001, 0.001, 0, 0)), V,
     "Pose must have no tilt, not (0, 0, 0.001, 0.001, 0, 0)"),
]


@pytest.mark.parametrize("make, error, message", CASES, ids=[c[2] for c in CASES])
def test_bad_parameters_are_refused_with_the_exact_message(make, error, message):
    with pytest.raises(error) as e:
        make()
    assert str(e.value) == message


@pytest.mark.parametrize("kwargs, error, message", [
    (dict(Ts=0), V, "Sample time must be a positive number, not 0"),
    (dict(Ts="330 us"), T, "Sample time must be a positive number, not '330 us'"),
    (dict(bandwidth=-10), V, "Bandwidth must be a positive number, not -10"),
    (dict(substeps=0), V, "Substeps must be a positive integer, not 0"),
    (dict(substeps=2.0), T, "Substeps must be a positive integer, not 2.0"),
    (dict(force_limit=0), V, "Force limit must be a positive number, not 0"),
    (dict(k_tolerance=math.inf), V, "K tolerance must be a positive number, not inf"),
])
def test_bad_simulation_parameters_are_refused(kwargs, error, message):
    with pytest.raises(error) as e:
        Simulation(Geometry(), None, None, **kwargs)
    assert str(e.value) == message


def test_bad_simulation_duration_is_refused(model, gain_tables):
    sim = Simulation(model.geometry, model, gain_tables)
    with pytest.raises(ValueError) as e:
        sim.run(lambda t: (0, 0, 0.001, 0, 0, 0), 0, (0, 0, 0.001, 0, 0, 0))
    assert str(e.value) == "Duration must be a positive number, not 0"


def _cli(capsys, *argv):
    with pytest.raises(SystemExit) as e:
        main(list(argv))
    out, err = capsys.readouterr()
    return e.value.code, out, err


@pytest.mark.parametrize("argv, message", [
    (["actuator", "--quick=1"], "mlcms actuator: error: argument --quick: ignored explicit argument '1'"),
    (["actuator", "--out"], "mlcms actuator: error: argument --out: expected one argument"),
    (["actuator", "--out", ""], "mlcms actuator: error: --out must be a folder path, not ''"),
    (["actuator", "--bogus"], "mlcms: error: unrecognized arguments: --bogus"),
    (["actuator", "more"], "mlcms: error: unrecognized arguments: more"),
    (["actuator", "--out", "/proc/actuator"],
     "mlcms actuator: error: --out '/proc/actuator' cannot be made: no folder can be created "
     "in '/proc' (No such file or directory)"),
    (["bench", "actuator", "--quick=yes"],
     "mlcms bench: error: argument --quick: ignored explicit argument 'yes'"),
    (["bench", "actuator", "--out", "x"], "mlcms: error: unrecognized arguments: --out x"),
    (["bench", "actuators"], "mlcms bench: error: argument area: invalid choice: 'actuators' "
                             f"(choose from {', '.join(repr(a) for a in (*AREAS, 'all'))})"),
])
def test_bad_command_lines_give_one_line_on_stderr_and_exit_2(capsys, argv, message):
    code, out, err = _cli(capsys, *argv)
    assert (code, out, err) == (2, "", message + "\n")


def test_out_at_a_file_or_below_one_is_refused_and_the_file_is_kept(capsys, tmp_path):
    f = tmp_path / "summary.json"
    f.write_text("previous run\n")
    code, out, err = _cli(capsys, "actuator", "--out", str(f))
    assert (code, out) == (2, "")
    assert err == f"mlcms actuator: error: --out {str(f)!r} is a file, not a folder\n"
    code, out, err = _cli(capsys, "actuator", "--quick", "--out", str(f / "plots"))
    assert (code, out) == (2, "")
    assert err == (f"mlcms actuator: error: --out {str(f / 'plots')!r} cannot be made: "
                   f"{str(f)!r} is a file\n")
    assert f.read_text() == "previous run\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]


def test_help_states_the_measured_run_times(capsys):
    code, out, err = _cli(capsys, "actuator", "--help")
    text = " ".join(out.split())
    assert code == 0 and err == ""
    assert "Measured on this 2-core machine, shared/busy: the FIRST full run takes" in text
    assert "--quick" in text and "min" in text
