"""A region that changes size (or moves) during a run: :func:`set_region`, :class:`RegionSchedule` and
:class:`RegionFollower`.

``model.set_region(simulation, geometry)`` gives every force of a running model and its coupling
driver a new geometry of the same kind, from the next step on:

- native backend: the new geometry is set on the WeightedLJForce and the MPCCollisionForce (where
  they evaluate w from positions) and on the BufferForce, and pushed into the Context with
  ``updateParametersInContext``;
- reference backend: the buffer force's global parameters are set in the Context, and the driver
  refreshes the per-particle w of the LJ force from the new geometry at once (and at every
  refresh after), and collides with it.

Particles that become atomistic where the region grows are brought in through the LJ force's
capped core (:attr:`~openmm_mpc.scene.parts.LennardJones.cap_distance`), so overlapping pairs are
pushed apart with a bounded force. The momentum handling is unchanged (the CMMotionRemover).

The buffer-force table F(q) was made for one buffer: it is kept where the new buffer covers the
same range of the table's coordinate (a sphere of the same radius and shell moved elsewhere: F(r)
is measured from the centre; a slab only when unchanged, its F_x(x) being in absolute x). Otherwise
a non-zero table would push where the old buffer was, so it is dropped to zero with a
:class:`RegionTableWarning`, and the scene's ``buffer_force_table`` file with it; iterate a new one
for the new region (``openmm-mpc equilibrate``) if the buffer force is needed there.
"""

import copy
import dataclasses
import warnings

import numpy as np
from openmm import unit

from openmm_mpc._units import to_md
from openmm_mpc.physics.geometry import minimum_image
from openmm_mpc.scene.region_change import changed_needs


class RegionTableWarning(UserWarning):
    """set_region dropped a buffer-force table that was made for the old region."""


def _table_fits(old, new):
    """Whether a table along the coordinate of ``old`` still describes the buffer of ``new``."""
    if old.periodic_coordinate:  # F_x(x) in absolute x: only the very same slab
        return old == new
    return old.inner_distance == new.inner_distance and old.buffer_width == new.buffer_width


def resized_scene(scene, geometry):
    """The scene with ``geometry`` (validated against its box like the scene's own), for a running model.

    Raises
    ------
    TypeError
        If ``geometry`` is not of the kind of the scene's geometry.
    ValueError
        If it does not fit the box (naming the parameter), or if the scene would need another set of
        forces (e.g. a slab that fills the box leaves no MPC, a region of zero size no LJ).
    """
    old = scene.geometry
    if type(geometry) is not type(old):
        raise TypeError(f"geometry: a running model keeps its kind of geometry ({type(old).__name__}); "
                        f"got {type(geometry).__name__}")
    if geometry.center is not None and geometry == dataclasses.replace(old, center=geometry.center):
        # Only the centre moved (a follower's every move): nothing the scene validates depends on where
        # a region lies in the periodic box (its fit, the cells, the table, a solute's fit are about
        # sizes), and the forces stay, so the scene is not validated again (it costs a move 0.4 ms).
        moved = copy.copy(scene)
        moved.geometry = geometry
        return moved
    table = scene.buffer_force_table
    if table is not None and not _table_fits(old, geometry.placed(scene.box.lengths)):
        table = None
    new = scene.replace(geometry=geometry, buffer_force_table=table)  # validates it against the box first
    changed = changed_needs(scene, geometry)
    if changed is not None:
        raise ValueError(f"geometry: {changed[0]} would change from {changed[1]} to {changed[2]}; a running model "
                         "keeps its forces (build a new model for this region)")
    return new


def set_region(model, simulation, geometry):
    """Make a running ``model`` (its Simulation ``simulation``) use ``geometry`` from the next step on.

    Parameters
    ----------
    model : CoupledModel
    simulation : openmm.app.Simulation
        Built from ``model.system``.
    geometry : SlabGeometry or SphereGeometry
        Of the model's kind; its centre None means the middle of the box.

    Returns
    -------
    Scene
        The model's new scene (also ``model.scene``).

    Warns
    -----
    RegionTableWarning
        When a non-zero buffer-force table made for the old region is dropped.
    """
    scene = resized_scene(model.scene, geometry)
    geometry = scene.geometry
    context = simulation.context
    for force in (model.lj_force, model.collision_force):
        if force is not None and not scene.fully_atomistic:  # w ≡ 1: a plain NonbondedForce
            model._backend.set_region(force, geometry, context)
    table = model.buffer_force
    if table is not None:
        if table.motion_correction_time != 0.0:
            step = simulation.currentStep
            table.set_region_velocity(_region_velocity(model.scene, geometry, table.moved_at_step, step), step, context)
        fits = _table_fits(table.geometry, geometry)
        table.set_geometry(geometry, context)
        if not fits and np.any(table.table != 0.0):
            warnings.warn("buffer_force_table: the buffer-force table was made for the old region and does not fit "
                          "the new one; it is dropped to zero (iterate one for the new region with `openmm-mpc "
                          "equilibrate`)", RegionTableWarning, stacklevel=3)
            table.clear(context)
    model.scene = scene
    if model.driver is not None:
        model.driver.use_scene(scene, context)
    return scene


def _region_velocity(scene, geometry, previous_step, step):
    """The centre's velocity (nm/ps) from ``scene``'s centre (the running model's, still the old one) to
    ``geometry``'s, over the MD steps from ``previous_step`` (the last move; None: none yet) to ``step``
    (minimum image; zero on the first move, or for a slab along y and z)."""
    if previous_step is None or step <= previous_step:
        return np.zeros(3)
    center = np.asarray(geometry.center, dtype=float).reshape(-1)
    displacement = minimum_image(center - np.asarray(scene.geometry.center, dtype=float).reshape(-1),
                                 np.asarray(scene.box.lengths, dtype=float)[:center.size])
    velocity = np.zeros(3)
    velocity[:center.size] = displacement / ((step - previous_step) * scene.run.time_step)
    return velocity


def interpolate_geometry(start, target, fraction):
    """The geometry a ``fraction`` (0 to 1) of the way from ``start`` to ``target``, both placed.

    Every length (a float, or a tuple of floats such as a sphere's centre) goes linearly; the
    other fields (the switching function) must be equal.

    >>> from openmm_mpc import SphereGeometry
    >>> interpolate_geometry(SphereGeometry(0.7, 0.7, (1, 1, 1)), SphereGeometry(1.4, 0.7, (1, 1, 2)), 0.5).center
    (1.0, 1.0, 1.5)
    """
    changes = {}
    for field in dataclasses.fields(start):
        a, b = getattr(start, field.name), getattr(target, field.name)
        if isinstance(a, float):
            changes[field.name] = a + fraction * (b - a)
        elif isinstance(a, tuple):
            changes[field.name] = tuple(x + fraction * (y - x) for x, y in zip(a, b))
        elif a != b:
            raise ValueError(f"{field.name}: a schedule changes lengths only; {a!r} and {b!r} differ")
    return start.replace(**changes)


class RegionUpdater:
    """Base of the reporters that change a running model's region every ``interval`` MD steps.

    Updates fall on steps ``start_step`` + k ``interval`` (k >= 0); a ``start_step`` of None is the
    step at :meth:`attach`. A subclass sets ``include`` (the state its report needs) and ``report``.
    """

    include = ()

    def __init__(self, model, interval, start_step):
        if isinstance(interval, bool) or int(interval) != interval or interval < 1:
            raise ValueError(f"interval: must be an integer >= 1, got {interval!r}")
        if start_step is not None and (isinstance(start_step, bool) or int(start_step) != start_step or start_step < 0):
            raise ValueError(f"start_step: must be an integer >= 0 or None, got {start_step!r}")
        self.model = model
        self.interval = int(interval)
        self.start_step = None if start_step is None else int(start_step)

    def attach(self, simulation):
        """Start the updates (at the simulation's current step unless a start_step was given),
        appended to its reporters."""
        if self.start_step is None:
            self.start_step = simulation.currentStep
        simulation.reporters.append(self)
        return simulation

    def describeNextReport(self, simulation):
        step = simulation.currentStep
        if step < self.start_step:
            steps = self.start_step - step
        else:
            steps = self.interval - (step - self.start_step) % self.interval
        return {"steps": steps, "periodic": False, "include": list(self.include)}


class RegionSchedule(RegionUpdater):
    """Reporter that takes the region of a running model linearly to ``target`` over ``duration``.

    Every ``interval`` steps after :meth:`attach` it calls :func:`set_region` with the geometry
    :func:`interpolate_geometry` gives at the elapsed fraction of ``duration``; from then on the
    region stays at ``target``.

    Parameters
    ----------
    model : CoupledModel
    target : SlabGeometry or SphereGeometry
        Of the model's kind; validated against the box at once.
    duration : float or Quantity
        ps.
    interval : int
        MD steps between updates (default 10: with 0.01 ps steps, R grows in steps of
        ΔR · 0.1 ps / duration, 0.0014 nm for 0.7 nm over 50 ps, far below σ).
    start_step : int or None
        The step at which the change begins (updates fall on ``start_step`` + k ``interval``);
        None (default): the step at :meth:`attach`. A scene's schedule gives its start, so that
        a resumed run keeps the steps and geometries of the run it continues.

    Example
    -------
    >>> schedule = RegionSchedule(model, SphereGeometry(1.4, 0.7), 50.0).attach(simulation)  # doctest: +SKIP
    """

    def __init__(self, model, target, duration, interval=10, start_step=None):
        self.start = model.scene.geometry
        self.target = resized_scene(model.scene, target).geometry
        self.duration = float(to_md(duration, unit.picosecond, "duration"))
        if not self.duration > 0.0:
            raise ValueError(f"duration: must be > 0 ps, got {self.duration}")
        super().__init__(model, interval, start_step)
        self.fraction = 0.0

    def report(self, simulation, state):
        if self.fraction >= 1.0 or simulation.currentStep < self.start_step:
            return
        elapsed = (simulation.currentStep - self.start_step) * self.model.scene.run.time_step
        self.fraction = min(1.0, elapsed / self.duration)
        set_region(self.model, simulation,
                   self.target if self.fraction >= 1.0 else interpolate_geometry(self.start, self.target, self.fraction))


def group_center(positions, masses, box_lengths):
    """Minimum-image centre of mass of a group of particles, wrapped into the box.

    The group is unwrapped around its first member (each position taken at its minimum image from
    it) before the mass-weighted average, so a group that straddles a periodic boundary gets the
    centre between its members, not the middle of the box.

    Parameters
    ----------
    positions : array_like, shape (n, 3)
        nm, wrapped or not.
    masses : array_like, shape (n,)
        Any unit (only their ratios count).
    box_lengths : array_like, shape (3,)
        nm, an orthorhombic box.

    Returns
    -------
    numpy.ndarray, shape (3,)
        nm, each coordinate in [0, L).
    """
    positions = np.asarray(positions, dtype=float)
    masses = np.asarray(masses, dtype=float)
    box = np.asarray(box_lengths, dtype=float)
    delta = minimum_image(positions - positions[0], box)
    center = positions[0] + masses @ delta / masses.sum()
    return np.mod(center, box)


class RegionFollower(RegionUpdater):
    """Reporter that keeps the region of a running model centred on a group of particles.

    Every ``interval`` steps after :meth:`attach` it moves the region's centre, through
    :func:`set_region` with ``geometry.replace(center=...)``, to the minimum-image centre of mass
    of ``atoms`` (:func:`group_center`); the sizes stay. A sphere's centre follows in x, y and z; a
    slab's centre is its x only (it spans y and z), so only the x of the centre of mass counts.
    Between updates the region stays where it was put, so it lags the group by at most the group's
    drift in ``interval`` steps.

    A sphere's buffer-force table F(r) is kept as it moves; a slab's F_x(x), in absolute x, does
    not fit a moved slab and is dropped to zero at the first move (:class:`RegionTableWarning`).

    Parameters
    ----------
    model : CoupledModel
    atoms : sequence of int
        Indices of the particles to follow (at least one, each in range).
    interval : int
        MD steps between updates (default 1).
    start_step : int or None
        Updates fall on ``start_step`` + k ``interval``; None (default): from the step at
        :meth:`attach`. A scene's follower counts from step 0, so a resume keeps the update steps.

    Example
    -------
    >>> follower = RegionFollower(model, atoms=range(10), interval=5).attach(simulation)  # doctest: +SKIP
    """

    include = ("positions",)

    def __init__(self, model, atoms, interval=1, start_step=None):
        atoms = np.asarray(list(atoms))
        n = model.n_particles
        if atoms.ndim != 1 or atoms.size == 0 or not np.issubdtype(atoms.dtype, np.integer):
            raise ValueError(f"atoms: must be a non-empty sequence of particle indices, got {atoms.tolist()!r}")
        if atoms.min() < 0 or atoms.max() >= n:
            raise ValueError(f"atoms: indices must be in [0, {n}), got {atoms.min()} to {atoms.max()}")
        super().__init__(model, interval, start_step)
        self.atoms = atoms

    def center(self, positions):
        """The centre the region takes for ``positions`` (N×3, nm): a tuple (sphere) or x (slab), nm."""
        box = self.model.scene.box.lengths
        center = group_center(np.asarray(positions)[self.atoms], self.model.masses[self.atoms], box)
        if self.model.scene.geometry.periodic_coordinate:  # a slab: its centre is an x
            return float(center[0])
        return tuple(float(c) for c in center)


    def report(self, simulation, state):
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        geometry = self.model.scene.geometry
        set_region(self.model, simulation, geometry.replace(center=self.center(positions)))
