import numpy as np
import pytest

from host.actuator import CoilArray, Filaments, MagnetArray, Platform, prototype


def test_prototype_array_is_10_by_10_poles_with_halbach_magnets_between_them():
    ma = prototype().magnets
    kinds = [k for k, *_ in ma.magnets()]
    assert kinds.count("main") == 100
    assert kinds.count("hx") == 90 and kinds.count("hy") == 90
    assert ma.main_width == pytest.approx(0.026)


def test_main_magnets_form_a_checkerboard_and_halbach_magnets_point_to_the_north_pole():
    ma = prototype().magnets
    mains = {(round(c[0] / ma.pole_pitch), round(c[1] / ma.pole_pitch)): p[2]
             for k, c, _, p in ma.magnets() if k == "main"}
    for (i, j), pz in mains.items():
        assert np.sign(pz) == (1 if (i + j) % 2 == 0 else -1)
    for kind, c, dim, pol in ma.magnets():
        if kind == "main":
            continue
        axis = 0 if kind == "hx" else 1
        assert dim[axis] == pytest.approx(ma.halbach_width)
        # The neighbour the magnetisation points at has its north face (-z) down.
        ahead = np.array(c[:2]) + np.sign(pol[axis]) * 0.5 * ma.pole_pitch * np.eye(2)[axis]
        key = (round(ahead[0] / ma.pole_pitch), round(ahead[1] / ma.pole_pitch))
        assert mains[key] < 0


def test_strong_side_of_the_array_faces_the_coils():
    g = prototype()
    col = g.magnets.magpylib_collection()
    c = g.magnets.centre
    tau = g.magnets.pole_pitch
    p = [c[0] - tau / 2, c[1] - tau / 2]
    below = abs(col.getB([p[0], p[1], -0.002])[2])
    above = abs(col.getB([p[0], p[1], g.magnets.height + 0.002])[2])
    assert below > 1.8 * above


def test_coil_array_is_11_by_9_on_the_240_degree_grid():
    co = prototype().coils
    c = co.centres()
    assert c.shape == (99, 3)
    assert co.pitch == pytest.approx(4 / 3 * 0.040)
    assert c[1, 0] - c[0, 0] == pytest.approx(0.16 / 3)
    assert c[11, 1] - c[0, 1] == pytest.approx(0.16 / 3)
    assert co.inner_radius == pytest.approx(0.0044)  # the 8.8 mm ceramic pin of table 2.2


@pytest.mark.parametrize("make, message", [
    (lambda: MagnetArray(pole_pitch=0), "Pole pitch must be a positive number, not 0"),
    (lambda: MagnetArray(halbach_width=0.05),
     "Halbach magnet width must be less than the pole pitch 0.04, not 0.05"),
    (lambda: MagnetArray(poles=(10,)), "Poles must be a pair of integers of at least 2, not (10,)"),
    (lambda: CoilArray(bundle_width=0.03),
     "Coil bundle width must be less than half the outer diameter 0.051, not 0.03"),
    (lambda: CoilArray(counts=(0, 9)), "Coil counts must be a pair of positive integers, not (0, 9)"),
    (lambda: Filaments(segments=12), "Segments per loop must be a positive multiple of 8, not 12"),
    (lambda: Filaments(radial=0), "Radial filament count must be an integer of at least 1, not 0"),
    (lambda: Platform(mass=-1), "Platform mass must be a positive number, not -1"),
])
def test_bad_parameters_are_rejected_with_exact_messages(make, message):
    with pytest.raises(ValueError) as e:
        make()
    assert str(e.value) == message
