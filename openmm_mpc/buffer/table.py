"""The table of the buffer force, shared by both backends: F sampled on a uniform grid in the
geometry's coordinate (x over the box for a slab, r over [0, L_min/2] for a sphere)."""

import numpy as np
from openmm import unit

from openmm_mpc._units import to_md_array

#: Default spacing of the table's nodes, nm.
TABLE_SPACING = 0.01


class BufferForceTable:
    """A force F(q) on n_bins + 1 uniform nodes over [0, extent], linear in between, with q the
    geometry's coordinate: F_x(x) over [0, L_x] (periodic) for a slab, the radial F(r) along the
    outward normal r̂ over [0, L_min/2] for a sphere.

    Subclasses hold the OpenMM force (``self.force``) and push a new table into it in ``_apply``.
    The force acts only on particles strictly inside the geometry's buffers (0 < w < 1), each
    widened ``core_reach`` nm into the core where one is given.

    Parameters
    ----------
    geometry : SlabGeometry or SphereGeometry
        Placed geometry (its centre set).
    box_lengths : sequence of 3 float
        Box edge lengths, nm.
    n_bins : int or None
        Number of table intervals; default None: intervals of about 0.01 nm (1120 in the default
        box), fine against the 0.1 nm over which the iterated force changes.
    core_reach : float
        How far (nm, >= 0, checked by the scene) the force reaches into the core from the buffer's
        inner edge. Default 0: the buffer only.

    Examples
    --------
    >>> from openmm_mpc import SphereGeometry
    >>> BufferForceTable(SphereGeometry(0.7, 0.9).placed((4.9,) * 3), (4.9,) * 3).n_bins  # 2.45 nm / 0.01 nm
    245
    """

    def __init__(self, geometry, box_lengths, n_bins=None, core_reach=0.0):
        extent = geometry.extent(box_lengths)
        if n_bins is None:
            n_bins = max(2, int(round(extent / TABLE_SPACING)))
        if n_bins < 2:
            raise ValueError(f"n_bins: need at least 2 table intervals, got {n_bins}")
        self.geometry = geometry
        #: nm into the core that the force reaches (0: the buffer only).
        self.core_reach = float(core_reach)
        self.box_lengths = tuple(float(length) for length in box_lengths)
        #: The coordinate's range [0, extent], nm (L_x for a slab).
        self.extent = extent
        self.n_bins = int(n_bins)
        self.bin_width = self.extent / self.n_bins
        self.grid = np.arange(self.n_bins + 1) * self.bin_width
        self.table = np.zeros(self.n_bins + 1)

    #: τ (ps) of the correction for the region's velocity; only the native table has one.
    motion_correction_time = 0.0
    #: The region's velocity the correction uses (nm/ps), and the MD step of the move it was measured
    #: at (None: no move yet); a checkpoint keeps both, so that a resumed run continues exactly.
    region_velocity = (0.0, 0.0, 0.0)
    moved_at_step = None

    def set_region_velocity(self, velocity, step, context=None):
        """The region's velocity (nm/ps) since its previous move, measured at MD step ``step``, for a motion
        correction; this table has none (native: NativeBufferForce)."""

    def set_table(self, x, force_x, context=None):
        """Set F from samples; linear interpolation onto the grid (periodic for a slab).

        Parameters
        ----------
        x : Quantity or array-like
            Sample coordinates, nm: x for a slab (need not be sorted; wrapped into the box), r for
            a sphere (sorted; held constant beyond the first and last sample).
        force_x : Quantity or array-like
            F at those coordinates, kJ/(mol nm): F_x for a slab, the outward F_r for a sphere.
        context : openmm.Context or None
            If given, the new table is pushed into this running Context.
        """
        x = to_md_array(x, unit.nanometer, "x")
        values = to_md_array(force_x, unit.kilojoule_per_mole / unit.nanometer, "force_x")
        if x.shape != values.shape or x.ndim != 1 or x.size < 2:
            raise ValueError(f"force_x: needs one value per x sample (got {values.shape} and {x.shape}, at least 2)")
        if self.geometry.periodic_coordinate:
            self.table = np.interp(self.grid, np.mod(x, self.extent), values, period=self.extent)
        else:
            self.table = np.interp(self.grid, x, values)
        self._apply(self.table, context)

    def set_geometry(self, geometry, context=None):
        """Act in the buffer of ``geometry`` (placed, of the same kind), with the same table.

        The table is not changed: whether it still fits the new buffer is the caller's decision
        (:func:`openmm_mpc.run.region.set_region` drops one that does not).
        """
        self.geometry = geometry
        self._apply_geometry(geometry, context)

    def clear(self, context=None):
        """Set F ≡ 0 (and push it into ``context``)."""
        self.table = np.zeros(self.n_bins + 1)
        self._apply(self.table, context)

    def _apply(self, table, context):
        raise NotImplementedError

    def _apply_geometry(self, geometry, context):
        raise NotImplementedError

    def force_on(self, x):
        """F that the table gives at coordinates ``x`` (nm), ignoring the buffer mask: for checks."""
        return np.interp(np.mod(x, self.extent) if self.geometry.periodic_coordinate else x, self.grid, self.table)


#: nm: a table node this far outside the layer still shapes the force inside it (linear interpolation
#: across the layer's edge), so only nodes beyond it count as unused.
EDGE_TOLERANCE = 1e-9


def first_unused_node(coordinates, forces, geometry, box_lengths, core_reach=0.0):
    """The first coordinate (nm) of a table node with F ≠ 0 outside the layer the force acts on (the buffer
    widened ``core_reach`` nm into the core; a node on the layer's edge counts as inside), or None.

    Such a value is never felt, so a scene that names the table would lose it without a word.

    Examples
    --------
    >>> from openmm_mpc import SphereGeometry
    >>> box = (6.0,) * 3
    >>> sphere = SphereGeometry(1.0, 0.5).placed(box)
    >>> first_unused_node([0.5, 1.0, 1.2, 1.6], [0.0, 2.0, 3.0, 0.0], sphere, box) is None
    True
    >>> first_unused_node([0.5, 1.0, 1.2, 1.6], [1.0, 2.0, 3.0, 0.0], sphere, box)
    0.5
    """
    coordinates, forces = np.asarray(coordinates, dtype=float), np.asarray(forces, dtype=float)
    start, width = geometry.reached_layer(core_reach)
    depth = geometry.distance(geometry.points_at(coordinates), box_lengths) - start
    unused = (forces != 0.0) & ((depth < -EDGE_TOLERANCE) | (depth > width + EDGE_TOLERANCE))
    return float(coordinates[unused][0]) if unused.any() else None


def check_table_acts(path, geometry, box_lengths, core_reach=0.0):
    """Raise ValueError naming ``buffer_force_table`` if the table file ``path`` has F ≠ 0 where the force
    never acts (:func:`first_unused_node`) in ``geometry`` (placed) with ``core_reach`` (nm)."""
    from openmm_mpc.buffer.iteration import read_table

    q, force = (values.value_in_unit(values.unit) for values in read_table(path))
    unused = first_unused_node(q, force, geometry, box_lengths, core_reach)
    if unused is not None:
        start, width = geometry.reached_layer(core_reach)
        raise ValueError(f"buffer_force_table: {path} has F nonzero at {geometry.coordinate_name} = {unused:g} nm, "
                         f"where the force never acts (only {start:g}-{start + width:g} nm from the region's centre); "
                         f"make the table 0 there or widen buffer_core_reach")
