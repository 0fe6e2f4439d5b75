"""Geometry of the planar actuator: quasi-Halbach magnet array and round coils.

All lengths in metres. The defaults are the prototype of thesis table 7.2 and
``shared/spec/system.md``; every number is a parameter.

Frames (thesis ch. 7.1.2):

* **world**: origin on the axis of the bottom-left coil, at the height of the
  resin surface that covers the coils; z up. Coils are fixed in this frame.
* **magnet frame**: origin at the centre of the bottom-left magnet pole, on the
  bottom surface of the magnets; x, y along the pole rows. At the zero pose
  (thesis: "the center of the bottom left magnet pole is aligned with the
  central axis of the bottom left coil") it coincides with the world frame
  shifted up by the airgap.

Magnet layout (thesis ch. 2.1.3, fig. 2.5, fig. 4.2): the main magnets are
squares of side ``tau - d`` centred on a square grid of pitch ``tau``,
magnetised vertically in a checkerboard: the magnet at pole index ``(i, j)``
has polarisation +z when ``i + j`` is even and -z otherwise, so that ``B_z``
below the array follows ``cos(pi x/tau) cos(pi y/tau)`` as in eq. 2.9. Between
two neighbouring main magnets sits a Halbach magnet ``d`` wide and ``tau - d``
long, magnetised horizontally towards the north pole of the two, i.e. the
magnet whose north face faces the coils (polarisation -z). That puts the
strong side of the array down, towards the coils (tested: the field below is
about twice that above). The ``d x d`` squares where Halbach magnets would
cross stay empty (glue). The array has no Halbach magnets around its
perimeter, so its outline is ``(n tau - d)`` square.
"""

from dataclasses import dataclass, field
import hashlib
import json

import numpy as np

from contract.checks import check_choice, check_int, check_real, is_int

__all__ = ["MagnetArray", "CoilArray", "Filaments", "Platform", "Geometry", "prototype",
           "BARE_PLATFORM", "LEVITATED_PLATFORM"]


def _positive(name, value):
    return check_real(value, name, minimum=0, above=True)


def _pair(name, value, minimum, rule):
    """A pair of integers of at least ``minimum`` (TypeError / ValueError)."""
    if not isinstance(value, tuple) or len(value) != 2 or not all(is_int(n) for n in value):
        raise TypeError(f"{name} must be {rule}, not {value!r}")
    if any(n < minimum for n in value):
        raise ValueError(f"{name} must be {rule}, not {value!r}")


@dataclass(frozen=True)
class MagnetArray:
    """Quasi-Halbach magnet array.

    Parameters
    ----------
    poles : (int, int)
        Number of poles along x and y.
    pole_pitch : float, m
        ``tau``, distance between neighbouring pole centres.
    halbach_width : float, m
        ``d``, width of the Halbach magnets; main magnets are ``tau - d`` square.
    height : float, m
        ``m_h``, magnet height.
    remanence : float, T
        ``B_r`` (polarisation) of every magnet.

    Raises
    ------
    ValueError
        On a non-positive dimension or ``halbach_width >= pole_pitch``.
    """

    poles: tuple = (10, 10)
    pole_pitch: float = 0.040
    halbach_width: float = 0.014
    height: float = 0.010
    remanence: float = 1.3

    def __post_init__(self):
        _pair("Poles", self.poles, 2, "a pair of integers of at least 2")
        _positive("Pole pitch", self.pole_pitch)
        _positive("Halbach magnet width", self.halbach_width)
        _positive("Magnet height", self.height)
        _positive("Remanence", self.remanence)
        if self.halbach_width >= self.pole_pitch:
            raise ValueError(f"Halbach magnet width must be less than the pole pitch "
                             f"{self.pole_pitch!r}, not {self.halbach_width!r}")

    @property
    def main_width(self):
        """Side of the square main magnets, m."""
        return self.pole_pitch - self.halbach_width

    @property
    def centre(self):
        """Centre of the array in the magnet frame (x, y), m."""
        return np.array([(self.poles[0] - 1) / 2, (self.poles[1] - 1) / 2]) * self.pole_pitch

    def polarity(self, i, j):
        """Sign of the vertical polarisation of main magnet ``(i, j)``: +1 (+z, its
        south face towards the coils) or -1 (-z, a north pole towards the coils)."""
        return 1 if (i + j) % 2 == 0 else -1

    def magnets(self):
        """Every magnet as ``(kind, centre (3,), dimension (3,), polarisation (3,))``.

        ``kind`` is ``"main"``, ``"hx"`` (Halbach between x-neighbours) or
        ``"hy"``. Centres are in the magnet frame (the bottom face at z = 0).
        """
        tau, d, h, br = self.pole_pitch, self.halbach_width, self.height, self.remanence
        w = tau - d
        out = []
        nx, ny = self.poles
        for i in range(nx):
            for j in range(ny):
                out.append(("main", (i * tau, j * tau, h / 2), (w, w, h),
                            (0.0, 0.0, br * self.polarity(i, j))))
        for i in range(nx - 1):
            for j in range(ny):
                # Points towards the neighbour whose north face faces the coils.
                sx = 1.0 if self.polarity(i, j) > 0 else -1.0
                out.append(("hx", ((i + 0.5) * tau, j * tau, h / 2), (d, w, h),
                            (sx * br, 0.0, 0.0)))
        for i in range(nx):
            for j in range(ny - 1):
                sy = 1.0 if self.polarity(i, j) > 0 else -1.0
                out.append(("hy", (i * tau, (j + 0.5) * tau, h / 2), (w, d, h),
                            (0.0, sy * br, 0.0)))
        return out

    def magpylib_collection(self):
        """The array as a :class:`magpylib.Collection` of cuboids (magnet frame)."""
        import magpylib

        cubes = [magpylib.magnet.Cuboid(polarization=pol, dimension=dim, position=c)
                 for _, c, dim, pol in self.magnets()]
        return magpylib.Collection(*cubes)


@dataclass(frozen=True)
class Filaments:
    """How a coil's winding cross-section is integrated: filament loops at the
    nodes of a product rule in radius and height.

    The current density is uniform over the rectangular cross-section, so the
    force per ampere-turn is the cross-section average of the loop force; each
    loop carries its rule weight of the ampere-turns. ``rule="gauss"``
    (Gauss-Legendre in both directions, the default) converges far faster
    than the midpoint rule: the convergence study in ``docs/actuator.md``
    (``python -m host.actuator``) chose 10 x 3 nodes and 48 points
    per loop, each within 1e-4 of the continuous winding, where the earlier
    5 x 3 midpoint bundle was 0.25-0.35 % low.

    Parameters
    ----------
    radial, axial : int
        Nodes across the bundle width and height.
    segments : int
        Points per loop (midpoint rule on the exact circle, which for a
        periodic integrand converges fast); a multiple of 8 keeps the loop
        symmetric under the mirrors and quarter turns that the look-up
        tables use.
    rule : {"gauss", "midpoint"}
        ``"midpoint"``: equal loops at the centres of equal cells (the model
        before the convergence study, kept to reproduce its figures).
    """

    radial: int = 10
    axial: int = 3
    segments: int = 48
    rule: str = "gauss"

    def __post_init__(self):
        check_int(self.radial, "Radial filament count", minimum=1)
        check_int(self.axial, "Axial filament count", minimum=1)
        rule = f"Segments per loop must be a positive multiple of 8, not {self.segments!r}"
        if not is_int(self.segments):
            raise TypeError(rule)
        if self.segments < 8 or self.segments % 8:
            raise ValueError(rule)
        check_choice(self.rule, "Filament rule", ("gauss", "midpoint"))

    def _unit(self, n):
        """Nodes on [0, 1] and weights summing to 1."""
        if self.rule == "gauss":
            x, w = np.polynomial.legendre.leggauss(n)
            return (x + 1) / 2, w / 2
        return (np.arange(n) + 0.5) / n, np.full(n, 1.0 / n)

    def nodes(self, coils):
        """Loop radii (radial,), heights (axial,) relative to the coil centre, m,
        and the share of one ampere-turn of each loop (radial, axial)."""
        xr, wr = self._unit(self.radial)
        xz, wz = self._unit(self.axial)
        radii = coils.inner_radius + xr * coils.bundle_width
        heights = (xz - 0.5) * coils.bundle_height
        return radii, heights, wr[:, None] * wz[None, :]


@dataclass(frozen=True)
class CoilArray:
    """Stationary array of round coils.

    Parameters
    ----------
    counts : (int, int)
        Coils along x and y (thesis ch. 7.1.2: 11 x 9).
    pitch : float, m
        Centre distance of neighbouring coils (240 electrical degrees: ``4/3 tau``).
    outer_diameter : float, m
        ``c_w``, coil width.
    bundle_width : float, m
        ``c_bw``, radial width of the winding.
    bundle_height : float, m
        ``c_bh``, height of the winding.
    cover : float, m
        Resin between the top of the coils and the surface the airgap is
        measured from (0.2 mm, ch. 7.1.2).
    """

    counts: tuple = (11, 9)
    pitch: float = 0.160 / 3
    outer_diameter: float = 0.051
    bundle_width: float = 0.0211
    bundle_height: float = 0.0114
    cover: float = 0.0002

    def __post_init__(self):
        _pair("Coil counts", self.counts, 1, "a pair of positive integers")
        _positive("Coil pitch", self.pitch)
        _positive("Coil outer diameter", self.outer_diameter)
        _positive("Coil bundle width", self.bundle_width)
        _positive("Coil bundle height", self.bundle_height)
        check_real(self.cover, "Coil cover", minimum=0)
        if 2 * self.bundle_width >= self.outer_diameter:
            raise ValueError(f"Coil bundle width must be less than half the outer diameter "
                             f"{self.outer_diameter!r}, not {self.bundle_width!r}")

    @property
    def inner_radius(self):
        return self.outer_diameter / 2 - self.bundle_width

    @property
    def outer_radius(self):
        return self.outer_diameter / 2

    def centres(self):
        """Coil centres (n, 3) in the world frame: axis position and the middle
        of the winding height. Coil ``k = iy * nx + ix``."""
        nx, ny = self.counts
        iy, ix = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
        z = -(self.cover + self.bundle_height / 2)
        return np.stack([ix.ravel() * self.pitch, iy.ravel() * self.pitch,
                         np.full(nx * ny, z)], axis=1)


@dataclass(frozen=True)
class Platform:
    """Rigid-body data of the levitated platform.

    The thesis gives two configurations (see ``BARE_PLATFORM`` and
    ``LEVITATED_PLATFORM``); the default is the levitated one of table 7.2.

    Parameters
    ----------
    mass : float, kg
    inertia : (float, float, float), kg m^2
        Principal moments about x, y, z through the centre of mass.
    com_height : float, m
        Height of the centre of mass above the bottom face of the magnets
        (assumed: the thesis gives none; 20 mm puts it in the honeycomb plates
        just above the 10 mm magnets).
    """

    mass: float = 20.5
    inertia: tuple = (0.2 * 20.5 / 13.7, 0.2 * 20.5 / 13.7, 0.4 * 20.5 / 13.7)
    com_height: float = 0.020

    def __post_init__(self):
        _positive("Platform mass", self.mass)
        if not isinstance(self.inertia, tuple) or len(self.inertia) != 3:
            raise TypeError(f"Inertia must be three positive numbers, not {self.inertia!r}")
        for j in self.inertia:
            _positive("Inertia", j)
        check_real(self.com_height, "Centre of mass height")


#: The platform alone (magnets, glue, honeycomb): 13.7 kg and 0.2 / 0.2 /
#: 0.4 kg m^2, the pair ch. 7.4.3 gives for the closed-loop step tests, which
#: ran before the manipulator was mounted (ch. 7.5).
BARE_PLATFORM = Platform(mass=13.7, inertia=(0.2, 0.2, 0.4))

#: Platform, manipulator and electronics: 20.5 kg (table 7.2). The thesis
#: gives no inertia for it; this scales the bare platform's by the mass ratio
#: 20.5 / 13.7 (assumed: the added 6.8 kg has the platform's radius of
#: gyration), 0.299 / 0.299 / 0.599 kg m^2.
LEVITATED_PLATFORM = Platform()


@dataclass(frozen=True)
class Geometry:
    """The whole actuator: magnets, coils, filament model and platform."""

    magnets: MagnetArray = field(default_factory=MagnetArray)
    coils: CoilArray = field(default_factory=CoilArray)
    filaments: Filaments = field(default_factory=Filaments)
    platform: Platform = field(default_factory=Platform)

    def __post_init__(self):
        for name, cls in (("magnets", MagnetArray), ("coils", CoilArray),
                          ("filaments", Filaments), ("platform", Platform)):
            value = getattr(self, name)
            if not isinstance(value, cls):
                raise TypeError(f"Geometry {name} must be a {cls.__name__}, not {value!r}")

    def com_magnet_frame(self):
        """Centre of mass in the magnet frame (3,), m."""
        c = self.magnets.centre
        return np.array([c[0], c[1], self.platform.com_height])

    def key(self, *parts):
        """A short hash of the magnetic geometry (and ``parts``) for caches."""
        d = {"magnets": self.magnets.__dict__, "coils": self.coils.__dict__,
             "filaments": self.filaments.__dict__, "parts": parts}
        text = json.dumps(d, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def prototype():
    """The thesis prototype (table 7.2, system.md)."""
    return Geometry()
