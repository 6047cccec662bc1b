"""A region whose centre moves along a path the user gives as a function of time: :class:`RegionPath`."""

import numpy as np
from openmm import unit

from openmm_mpc._units import to_md, to_md_array
from openmm_mpc.run.region import RegionUpdater, set_region


class RegionPath(RegionUpdater):
    """Reporter that puts the region's centre at ``center_at(t)`` every ``interval`` steps.

    ``t`` is the simulation's time (MD step count times the scene's time step), passed as an
    openmm.unit Quantity in ps. The function returns the centre: a sphere's (x, y, z) or a slab's
    x, as a Quantity or in bare nm; it is wrapped into the box. The sizes stay; the move goes
    through :func:`~openmm_mpc.run.region.set_region`, so a sphere's buffer-force table is kept.
    Updates fall on steps ``start_step`` + k ``interval``, so that between them the region lags
    the path by at most its movement in ``interval`` steps.

    Parameters
    ----------
    model : CoupledModel
    center_at : callable
        ``center_at(time)``, time a Quantity (ps), returning the centre (nm).
    interval : int
        MD steps between updates (default 1).
    start_step : int or None
        First update step; None (default): the step at :meth:`attach`.

    Example
    -------
    >>> circle = lambda t: (2.1 + 0.5 * np.cos(t / (100 * unit.picosecond)), 2.1, 2.1)
    >>> RegionPath(model, circle, interval=5).attach(simulation)  # doctest: +SKIP
    """

    def __init__(self, model, center_at, interval=1, start_step=None):
        if not callable(center_at):
            raise TypeError(f"center_at: expected a function of time, got {type(center_at).__name__}")
        super().__init__(model, interval, start_step)
        self.center_at = center_at

    def center(self, time):
        """The centre at ``time`` (ps, a Quantity or bare), wrapped into the box: a tuple (sphere) or x (slab), nm."""
        time = to_md(time, unit.picosecond, "time") * unit.picosecond
        box = np.asarray(self.model.scene.box.lengths, dtype=float)
        value = self.center_at(time)
        if self.model.scene.geometry.periodic_coordinate:  # a slab: its centre is an x
            return float(np.mod(to_md(value, unit.nanometer, "center_at"), box[0]))
        if isinstance(value, (tuple, list)):  # components may be Quantities each
            value = [to_md(component, unit.nanometer, "center_at") for component in value]
        center = to_md_array(value, unit.nanometer, "center_at")
        if center.shape != (3,):
            raise ValueError(f"center_at: a sphere's centre is (x, y, z), got {center.tolist()!r}")
        return tuple(float(c) for c in np.mod(center, box))

    def report(self, simulation, state):
        time = simulation.currentStep * self.model.scene.run.time_step
        geometry = self.model.scene.geometry
        set_region(self.model, simulation, geometry.replace(center=self.center(time)))
