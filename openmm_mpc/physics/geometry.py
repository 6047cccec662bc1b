"""Resolution geometry: where the fluid is atomistic (w = 1), hybrid (0 < w < 1) or MPC (w = 0).

A geometry answers, for positions (N×3, nm) in a periodic box of edge lengths ``box_lengths``
(3 values, nm): the switching weight w (``switching_weight``), whether a position lies strictly
inside the hybrid layer (``in_buffer``), and its own coordinate (``coordinate``: x for a slab, the
distance r from the centre for a sphere), along which profiles and the buffer force are binned
over ``[0, extent(box_lengths)]``. w falls from 1 to 0 across ``buffer_width`` beyond the distance
``inner_distance`` from the centre, by the geometry's switching function.
"""

import numpy as np

from openmm_mpc.physics.switching import CosSquaredSwitching, switching_from_name
from openmm_mpc.scene.spec import NANOMETER, Part, component, quantity, tagged_from_dict, vector


def _switching(value, name):
    if not callable(getattr(value, "weight", None)):
        raise TypeError(f"{name}: must have a weight(depth) method")
    return value


def _switching_field():
    return component(_switching, lambda value: value.name, switching_from_name, CosSquaredSwitching,
                     type_text="object with weight(depth)", doc="The switching function")


def minimum_image(delta, box):
    """``delta`` (nm) folded into [−L/2, L/2] (np.round is round-half-even, as the C++ std::nearbyint)."""
    return delta - box * np.round(delta / box)


def points_along_x(x):
    """Points (N×3, nm) at ``x`` (nm) on the x axis: how to ask a slab about x alone.

    >>> points_along_x([1.0, 2.0]).tolist()
    [[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
    """
    points = np.zeros((np.size(x), 3))
    points[:, 0] = x
    return points


class SwitchedRegion:
    """What every geometry derives from its ``distance``, ``inner_distance`` and ``buffer_width``."""

    def switching_weight(self, positions, box_lengths):
        """w of each of ``positions`` (N×3, nm) in a box of edges ``box_lengths`` (nm)."""
        distance = self.distance(positions, box_lengths)
        inner = self.inner_distance
        if self.buffer_width == 0.0:
            return (distance < inner).astype(float)
        return np.where(distance < inner, 1.0, self.switching.weight((distance - inner) / self.buffer_width))

    def reached_layer(self, core_reach=0.0):
        """(inner edge, width) in nm of the hybrid layer widened ``core_reach`` nm (>= 0) into the core, no
        nearer the centre than 0: where a buffer force that reaches into the core acts (as the plugin's
        BufferForce widens its layer)."""
        reach = min(core_reach, self.inner_distance)
        return self.inner_distance - reach, self.buffer_width + reach

    def in_buffer(self, positions, box_lengths, core_reach=0.0):
        """True where 0 < w < 1, i.e. strictly inside the hybrid layer; with ``core_reach`` inside the layer
        widened into the core (:meth:`reached_layer`)."""
        start, width = self.reached_layer(core_reach)
        depth = self.distance(positions, box_lengths) - start
        return (depth > 0.0) & (depth < width)

    @property
    def is_empty(self):
        """True when no position has w > 0 (a pure MPC box)."""
        return self.inner_distance + self.buffer_width == 0


class SlabGeometry(SwitchedRegion, Part):
    """An atomistic slab normal to x, with a hybrid buffer on each side, in a periodic box.

    With s the minimum-image distance |x − center| along x:
    w = 1 for s < atomistic_width/2, w falls from 1 to 0 across the next ``buffer_width``,
    w = 0 beyond. ``atomistic_width = buffer_width = 0`` is a pure MPC box; a slab as wide as
    the box is a pure LJ box. Its coordinate is x in [0, L_x) (periodic), binned in bins of
    equal width.

    Examples
    --------
    >>> geometry = SlabGeometry(2.1, 1.4).placed((11.2, 3.5, 3.5))
    >>> round(float(geometry.switching_weight([[5.6 + 1.05 + 0.7, 0, 0]], (11.2, 3.5, 3.5))[0]), 12)
    0.5
    """

    tag = ("kind", "slab")
    coordinate_name = "x"
    periodic_coordinate = True

    atomistic_width: float = quantity(NANOMETER, low=0.0, doc="Full width of the region with w = 1")
    buffer_width: float = quantity(NANOMETER, low=0.0, doc="Width of each hybrid layer")
    center: float = quantity(NANOMETER, None, optional=True,
                             doc="x of the slab's mid-plane; None: the middle of the box (set by the scene)")
    switching: object = _switching_field()

    @property
    def total_width(self):
        """Atomistic slab plus both buffers, nm."""
        return self.atomistic_width + 2.0 * self.buffer_width

    @property
    def inner_distance(self):
        """Distance from the mid-plane where the buffer starts, atomistic_width/2 (nm)."""
        return 0.5 * self.atomistic_width

    def check_fits(self, box_lengths):
        """Raise ValueError unless the slab and its buffers fit in the box along x."""
        if self.total_width > box_lengths[0] * (1 + 1e-12):
            raise ValueError(f"geometry: atomistic_width + 2 buffer_width = {self.total_width} nm is wider "
                             f"than the box along x ({box_lengths[0]} nm)")

    def fills_box(self, box_lengths):
        """True when w = 1 everywhere (the slab is as wide as the box)."""
        return self.atomistic_width >= box_lengths[0]

    def placed(self, box_lengths):
        """A copy whose centre is fixed (the box middle where none was given)."""
        return self.replace(center=0.5 * box_lengths[0] if self.center is None else self.center)

    def distance_from_center(self, x, box_x):
        """Minimum-image |x − center| along x, nm."""
        return np.abs(minimum_image(np.asarray(x, dtype=float) - self.center, box_x))

    def distance(self, positions, box_lengths):
        """Minimum-image |x − center| of each of ``positions`` (N×3, nm)."""
        return self.distance_from_center(np.asarray(positions, dtype=float)[:, 0], box_lengths[0])

    def coordinate(self, positions, box_lengths):
        """x of each position wrapped into [0, L_x), nm."""
        return np.mod(np.asarray(positions, dtype=float)[:, 0], box_lengths[0])

    def extent(self, box_lengths):
        """The coordinate's range [0, L_x], nm."""
        return float(box_lengths[0])

    def points_at(self, coordinate):
        """Points (N×3, nm) whose coordinate is ``coordinate``: on the x axis."""
        return points_along_x(coordinate)

    def profile_bins(self, positions, box_lengths, n_bins):
        """Index of the equal-width x bin of each position (all in [0, n_bins))."""
        x = self.coordinate(positions, box_lengths)
        return np.minimum((x / box_lengths[0] * n_bins).astype(np.int64), n_bins - 1)

    def profile_edges(self, box_lengths, n_bins):
        """Bin edges along x, nm."""
        return np.linspace(0.0, box_lengths[0], n_bins + 1)

    def bin_volume(self, box_lengths, n_bins):
        """Volume of each (equal) bin, nm³."""
        return box_lengths[0] / n_bins * box_lengths[1] * box_lengths[2]

    def profile_bin_count(self, box_lengths, width):
        """Bins about ``width`` (nm) wide over [0, L_x]."""
        return max(1, int(round(box_lengths[0] / width)))

    def buffer_intervals(self, box_x, core_reach=0.0):
        """The two hybrid layers as (start, end) x intervals in [0, box_x), nm (may wrap), start on the
        core's side; ``core_reach`` (nm) moves each start that far into the core (at most to the centre)."""
        half = 0.5 * self.atomistic_width
        start = self.reached_layer(core_reach)[0]
        return [((self.center + sign * start) % box_x, (self.center + sign * (half + self.buffer_width)) % box_x)
                for sign in (-1.0, 1.0)]


class SphereGeometry(SwitchedRegion, Part):
    """An atomistic sphere with a hybrid shell around it, in a periodic box.

    With r the minimum-image distance of a position from ``center``: w = 1 for r < R
    (``atomistic_radius``), w falls from 1 to 0 across the shell R < r < R + ``buffer_width``
    (cos² by default), w = 0 beyond. The sphere and its shell must fit in half the smallest box
    edge, so that a particle sees one image of the region. Its coordinate is r over
    [0, L_min/2]; profiles bin it in shells of equal volume (the corners of the box beyond
    L_min/2 are in no bin).

    Examples
    --------
    >>> box = (4.9, 4.9, 4.9)
    >>> sphere = SphereGeometry(0.7, 0.9).placed(box)
    >>> sphere.center
    (2.45, 2.45, 2.45)
    >>> [round(float(w), 12) for w in sphere.switching_weight([[2.45, 2.45, 2.45 + 0.7 + 0.45],
    ...                                                        [2.45, 2.45, 2.45 - 2.45]], box)]
    [0.5, 0.0]
    """

    tag = ("kind", "sphere")
    coordinate_name = "r"
    periodic_coordinate = False

    atomistic_radius: float = quantity(NANOMETER, low=0.0, doc="Radius R of the region with w = 1")
    buffer_width: float = quantity(NANOMETER, low=0.0, doc="Thickness of the hybrid shell around it")
    center: tuple = vector(NANOMETER, None, optional=True,
                           doc="Centre of the sphere (x, y, z); None: the middle of the box (set by the scene)")
    switching: object = _switching_field()

    @property
    def inner_distance(self):
        """Radius where the shell starts, R (nm)."""
        return self.atomistic_radius

    @property
    def outer_radius(self):
        """R + buffer_width, nm: beyond it w = 0."""
        return self.atomistic_radius + self.buffer_width

    def buffer_intervals(self, box_x, core_reach=0.0):
        """The hybrid shell as one (start, end) interval of r, nm (``box_x`` unused: as the slab's), its
        start ``core_reach`` nm into the core (at most to r = 0)."""
        return [(self.reached_layer(core_reach)[0], self.outer_radius)]

    def check_fits(self, box_lengths):
        """Raise ValueError unless R + buffer_width ≤ half the smallest box edge."""
        half = 0.5 * min(box_lengths)
        if self.outer_radius > half * (1 + 1e-12):
            raise ValueError(f"atomistic_radius: atomistic_radius + buffer_width = {self.outer_radius} nm exceeds "
                             f"half the smallest box edge ({half} nm); a particle would see two images of the sphere")

    def fills_box(self, box_lengths):
        """Never: a sphere that fits in the box leaves its corners with w = 0."""
        return False

    def placed(self, box_lengths):
        """A copy whose centre is fixed (the box middle where none was given)."""
        return self.replace(center=tuple(0.5 * float(length) for length in box_lengths)
                            if self.center is None else self.center)

    def distance(self, positions, box_lengths):
        """Minimum-image distance r of each of ``positions`` (N×3, nm) from the centre, nm."""
        delta = minimum_image(np.asarray(positions, dtype=float) - np.asarray(self.center),
                               np.asarray(box_lengths, dtype=float))
        # Written out (not np.sum) so that the C++ weight rounds alike: (dx² + dy²) + dz².
        return np.sqrt(delta[:, 0] * delta[:, 0] + delta[:, 1] * delta[:, 1] + delta[:, 2] * delta[:, 2])

    def coordinate(self, positions, box_lengths):
        """r of each position, nm."""
        return self.distance(positions, box_lengths)

    def extent(self, box_lengths):
        """The coordinate's range [0, L_min/2], nm."""
        return 0.5 * float(min(box_lengths))

    def points_at(self, coordinate):
        """Points (N×3, nm) at distances ``coordinate`` (≤ L_min/2) from the centre, along +x."""
        return np.asarray(self.center) + points_along_x(coordinate)

    def profile_bins(self, positions, box_lengths, n_bins):
        """Index of the equal-volume shell of each position; n_bins beyond L_min/2 (in no bin)."""
        fraction = (self.distance(positions, box_lengths) / self.extent(box_lengths)) ** 3
        return np.minimum((fraction * n_bins).astype(np.int64), n_bins)

    def profile_edges(self, box_lengths, n_bins):
        """Shell radii r_k = (L_min/2) (k/n)^(1/3), nm: shells of equal volume."""
        return self.extent(box_lengths) * np.cbrt(np.arange(n_bins + 1) / n_bins)

    def bin_volume(self, box_lengths, n_bins):
        """Volume of each (equal) shell, nm³."""
        return 4.0 / 3.0 * np.pi * self.extent(box_lengths) ** 3 / n_bins

    def profile_bin_count(self, box_lengths, width):
        """Shells of equal volume that are at most about ``width`` (nm) thick from R outward.

        A shell at radius r is (L_min/2)³ / (3 n r²) thick, largest at the inner edge of the
        buffer, where n makes it ``width`` (at r = ``width`` for R < ``width``); the core inside R
        is resolved more coarsely.
        """
        inner = max(self.atomistic_radius, width)
        return max(1, int(round(self.extent(box_lengths) ** 3 / (3.0 * inner**2 * width))))


GEOMETRIES = (SlabGeometry, SphereGeometry)


def geometry_from_dict(data):
    """The geometry of a scene's ``[geometry]`` table (its ``kind`` picks the class)."""
    return tagged_from_dict(GEOMETRIES, data, "geometry", "slab")
