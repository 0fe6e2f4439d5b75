import numpy as np
import pytest

from host.actuator import BARE_PLATFORM, LEVITATED_PLATFORM, prototype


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


def test_the_two_platforms_pair_mass_and_inertia_as_the_thesis_does():
    # ch. 7.4.3: the 13.7 kg platform has 0.2 / 0.2 / 0.4 kg m^2
    assert BARE_PLATFORM.mass == 13.7 and BARE_PLATFORM.inertia == (0.2, 0.2, 0.4)
    # table 7.2: 20.5 kg levitated; its inertia is the bare one scaled by the mass
    assert LEVITATED_PLATFORM.mass == 20.5 and prototype().platform == LEVITATED_PLATFORM
    assert np.allclose(np.array(LEVITATED_PLATFORM.inertia) / LEVITATED_PLATFORM.mass,
                       np.array(BARE_PLATFORM.inertia) / BARE_PLATFORM.mass)
