"""Resolution geometry: where the fluid is atomistic (w = 1), hybrid (0 < w < 1) or MPC (w = 0)."""

import numpy as np
from openmm import unit

from openmm_mpc._units import to_md
from openmm_mpc.physics.switching import CosSquaredSwitching, switching_from_name


class SlabGeometry:
    """An atomistic slab normal to x, with a hybrid buffer on each side, in a periodic box.

    With s the minimum-image distance |x − center| along x:
    w = 1 for s < atomistic_width/2, w falls from 1 to 0 across the next ``buffer_width``,
    w = 0 beyond. ``atomistic_width = buffer_width = 0`` is a pure MPC box; a slab as wide as
    the box is a pure LJ box.

    Parameters
    ----------
    center : Quantity or float
        x of the slab's mid-plane, nm. Default None: the middle of the box (set by the scene).
    atomistic_width : Quantity or float
        Full width of the region with w = 1, nm (>= 0).
    buffer_width : Quantity or float
        Width of each hybrid layer, nm (>= 0).
    switching : object with ``weight(depth)``
        The switching function; default :class:`CosSquaredSwitching`.
    """

    kind = "slab"

    def __init__(self, atomistic_width, buffer_width, center=None, switching=None):
        self.atomistic_width = to_md(atomistic_width, unit.nanometer, "atomistic_width")
        self.buffer_width = to_md(buffer_width, unit.nanometer, "buffer_width")
        self.center = None if center is None else to_md(center, unit.nanometer, "center")
        if self.atomistic_width < 0:
            raise ValueError(f"atomistic_width: must be >= 0 nm, got {self.atomistic_width}")
        if self.buffer_width < 0:
            raise ValueError(f"buffer_width: must be >= 0 nm, got {self.buffer_width}")
        self.switching = CosSquaredSwitching() if switching is None else switching
        if not callable(getattr(self.switching, "weight", None)):
            raise TypeError("switching: must have a weight(depth) method")

    @property
    def total_width(self):
        """Atomistic slab plus both buffers, nm."""
        return self.atomistic_width + 2.0 * self.buffer_width

    def placed(self, box_x):
        """A copy whose centre is fixed (the box middle where none was given)."""
        center = 0.5 * box_x if self.center is None else self.center
        return SlabGeometry(self.atomistic_width, self.buffer_width, center, self.switching)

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

    def to_dict(self):
        data = {"kind": self.kind, "atomistic_width_nm": self.atomistic_width, "buffer_width_nm": self.buffer_width,
                "switching": self.switching.name}
        if self.center is not None:
            data["center_nm"] = self.center
        return data

    @classmethod
    def from_dict(cls, data):
        data = dict(data)
        kind = data.pop("kind", cls.kind)
        if kind != cls.kind:
            raise ValueError(f"geometry.kind: unknown geometry {kind!r}; allowed: ['slab']")
        switching = switching_from_name(data.pop("switching", "cos2"))
        center = data.pop("center_nm", None)
        try:
            atomistic_width = data.pop("atomistic_width_nm")
            buffer_width = data.pop("buffer_width_nm")
        except KeyError as missing:
            raise ValueError(f"geometry: missing key {missing}") from None
        if data:
            raise ValueError(f"geometry: unknown keys {sorted(data)}")
        return cls(atomistic_width, buffer_width, center, switching)

    def __eq__(self, other):
        return isinstance(other, SlabGeometry) and self.to_dict() == other.to_dict()

    def __repr__(self):
        return (f"SlabGeometry(atomistic_width={self.atomistic_width} nm, buffer_width={self.buffer_width} nm, "
                f"center={self.center}, switching={self.switching!r})")


GEOMETRIES = {SlabGeometry.kind: SlabGeometry}


def geometry_from_dict(data):
    kind = data.get("kind", "slab")
    if kind not in GEOMETRIES:
        raise ValueError(f"geometry.kind: unknown geometry {kind!r}; allowed: {sorted(GEOMETRIES)}")
    return GEOMETRIES[kind].from_dict(data)
