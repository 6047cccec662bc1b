"""The table of the buffer force, shared by both backends: F(x) sampled on a uniform grid over the box."""

import numpy as np
from openmm import unit

from openmm_mpc._units import to_md_array

#: Default spacing of the table's nodes, nm.
TABLE_SPACING = 0.01


class BufferForceTable:
    """A force F_x(x) on n_bins + 1 uniform nodes over [0, box_x], linear in between.

    Subclasses hold the OpenMM force (``self.force``) and push a new table into it in ``_apply``.
    The force acts only on particles strictly inside the geometry's buffers (0 < w < 1).

    Parameters
    ----------
    geometry : SlabGeometry
        Placed geometry (its centre set).
    box_x : float
        Box length along x, nm.
    n_bins : int or None
        Number of table intervals; default None: intervals of about 0.01 nm (1120 in the default
        box), fine against the 0.1 nm over which the iterated force changes.
    """

    def __init__(self, geometry, box_x, n_bins=None):
        if n_bins is None:
            n_bins = max(2, int(round(float(box_x) / TABLE_SPACING)))
        if n_bins < 2:
            raise ValueError(f"n_bins: need at least 2 table intervals, got {n_bins}")
        self.geometry = geometry
        self.box_x = float(box_x)
        self.n_bins = int(n_bins)
        self.bin_width = self.box_x / self.n_bins
        self.grid = np.arange(self.n_bins + 1) * self.bin_width
        self.table = np.zeros(self.n_bins + 1)

    def set_table(self, x, force_x, context=None):
        """Set F(x) from samples; linear interpolation (periodic) onto the grid.

        Parameters
        ----------
        x : Quantity or array-like
            Sample positions along x, nm (need not be sorted; wrapped into the box).
        force_x : Quantity or array-like
            F_x at those positions, kJ/(mol nm).
        context : openmm.Context or None
            If given, the new table is pushed into this running Context.
        """
        x = to_md_array(x, unit.nanometer, "x")
        values = to_md_array(force_x, unit.kilojoule_per_mole / unit.nanometer, "force_x")
        if x.shape != values.shape or x.ndim != 1 or x.size < 2:
            raise ValueError(f"force_x: needs one value per x sample (got {values.shape} and {x.shape}, at least 2)")
        self.table = np.interp(self.grid, np.mod(x, self.box_x), values, period=self.box_x)
        self._apply(self.table, context)

    def _apply(self, table, context):
        raise NotImplementedError

    def force_on(self, x):
        """F_x that the table gives at positions ``x`` (nm), ignoring the buffer mask: for checks."""
        return np.interp(np.mod(x, self.box_x), self.grid, self.table)
