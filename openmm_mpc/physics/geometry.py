"""Resolution geometry: where the fluid is atomistic (w = 1), hybrid (0 < w < 1) or MPC (w = 0)."""

import numpy as np

from openmm_mpc.physics.switching import CosSquaredSwitching, switching_from_name
from openmm_mpc.scene.spec import NANOMETER, Part, component, quantity, tagged_from_dict


def _switching(value, name):
    if not callable(getattr(value, "weight", None)):
        raise TypeError(f"{name}: must have a weight(depth) method")
    return value


class SlabGeometry(Part):
    """An atomistic slab normal to x, with a hybrid buffer on each side, in a periodic box.

    With s the minimum-image distance |x − center| along x:
    w = 1 for s < atomistic_width/2, w falls from 1 to 0 across the next ``buffer_width``,
    w = 0 beyond. ``atomistic_width = buffer_width = 0`` is a pure MPC box; a slab as wide as
    the box is a pure LJ box.

    Examples
    --------
    >>> geometry = SlabGeometry(2.1, 1.4).placed(11.2)
    >>> round(float(geometry.switching_weight([5.6 + 1.05 + 0.7], 11.2)[0]), 12)  # half-way into the buffer
    0.5
    """

    tag = ("kind", "slab")

    atomistic_width: float = quantity(NANOMETER, low=0.0, doc="Full width of the region with w = 1")
    buffer_width: float = quantity(NANOMETER, low=0.0, doc="Width of each hybrid layer")
    center: float = quantity(NANOMETER, None, optional=True,
                             doc="x of the slab's mid-plane; None: the middle of the box (set by the scene)")
    switching: object = component(_switching, lambda value: value.name, switching_from_name, CosSquaredSwitching,
                                  type_text="object with weight(depth)", doc="The switching function")

    @property
    def total_width(self):
        """Atomistic slab plus both buffers, nm."""
        return self.atomistic_width + 2.0 * self.buffer_width

    def placed(self, box_x):
        """A copy whose centre is fixed (the box middle where none was given)."""
        return self.replace(center=0.5 * box_x if self.center is None else self.center)

    def distance_from_center(self, x, box_x):
        """Minimum-image |x − center| along x, nm."""
        delta = np.asarray(x, dtype=float) - self.center
        delta -= box_x * np.round(delta / box_x)
        return np.abs(delta)

    def switching_weight(self, x, box_x):
        """w(x) for an array of x coordinates (nm) in a box of length ``box_x`` (nm)."""
        distance = self.distance_from_center(x, box_x)
        half = 0.5 * self.atomistic_width
        if self.buffer_width == 0.0:
            return (distance < half).astype(float)
        return np.where(distance < half, 1.0, self.switching.weight((distance - half) / self.buffer_width))

    def in_buffer(self, x, box_x):
        """True where 0 < w(x) < 1, i.e. strictly inside a hybrid layer."""
        depth = self.distance_from_center(x, box_x) - 0.5 * self.atomistic_width
        return (depth > 0.0) & (depth < self.buffer_width)

    def buffer_intervals(self, box_x):
        """The two hybrid layers as (start, end) x intervals in [0, box_x), nm (may wrap)."""
        half = 0.5 * self.atomistic_width
        return [((self.center + sign * half) % box_x, (self.center + sign * (half + self.buffer_width)) % box_x)
                for sign in (-1.0, 1.0)]


def geometry_from_dict(data):
    """The geometry of a scene's ``[geometry]`` table (its ``kind`` picks the class)."""
    return tagged_from_dict((SlabGeometry,), data, "geometry", "slab")
