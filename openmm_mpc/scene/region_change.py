"""How a scene's region changes during its run, declared in the scene (and its TOML): a schedule to a
target geometry, or a region that follows a group of particles.

Each part checks itself against the scene (:meth:`check_scene`) and becomes the reporter of
:mod:`openmm_mpc.run.region` that does the change (:meth:`reporter`). Both count their updates
from step 0 of the run, not from the step a process started at, so a resumed run changes its
region at the same steps and to the same geometry as one that never stopped.

In TOML::

    [region_change]
    kind = "schedule"
    duration_ps = 50.0
    interval = 10

    [region_change.target]
    kind = "sphere"
    atomistic_radius_nm = 1.4
    buffer_width_nm = 0.7

or ``kind = "follow"`` with ``atoms = [0, 1, 2]``, ``interval`` and ``remove_buffer_net_force``.
"""

import numbers

from openmm_mpc.buffer.motion_correction import MOTION_CORRECTION_SHAPES
from openmm_mpc.physics.geometry import GEOMETRIES, geometry_from_dict
from openmm_mpc.scene.spec import MISSING, PICOSECOND, Part, choice, component, flag, integer, quantity, tagged_from_dict


def _geometry(value, name):
    if not isinstance(value, GEOMETRIES):
        raise TypeError(f"{name}: expected one of {[cls.__name__ for cls in GEOMETRIES]}, got {type(value).__name__}")
    return value


def _atom_indices(value, name):
    try:
        atoms = tuple(value)
    except TypeError:
        raise TypeError(f"{name}: expected a sequence of particle indices, got {type(value).__name__}") from None
    if not atoms or not all(isinstance(atom, numbers.Integral) and not isinstance(atom, bool) and atom >= 0
                            for atom in atoms):
        raise ValueError(f"{name}: must be a non-empty list of particle indices (integers >= 0), got {list(atoms)!r}")
    return tuple(int(atom) for atom in atoms)


class GeometrySchedule(Part):
    """The region taken linearly from the scene's geometry to ``target`` over ``duration``, from ``start``.

    Every length of the geometry (radius or width, buffer width, centre) goes linearly in time;
    before ``start`` the region is the scene's, after ``start + duration`` it is ``target``.
    Particles that become atomistic as the region grows come in through the LJ force's capped
    core (see :class:`~openmm_mpc.run.region.RegionSchedule`).

    Examples
    --------
    >>> from openmm_mpc import SphereGeometry
    >>> GeometrySchedule(SphereGeometry(1.4, 0.7), duration=50.0).to_dict()["duration_ps"]
    50.0
    """

    tag = ("kind", "schedule")

    target: object = component(_geometry, lambda geometry: geometry.to_dict(), geometry_from_dict, MISSING,
                               type_text="SlabGeometry or SphereGeometry",
                               doc="The geometry at the end; of the scene's kind, fitting its box")
    duration: float = quantity(PICOSECOND, low=0.0, low_open=True, doc="Time over which the region changes")
    start: float = quantity(PICOSECOND, 0.0, low=0.0, doc="Time at which the change begins")
    interval: int = integer(10, doc="MD steps between updates of the region")
    #: A schedule is not tied to particles: the buffer's net force goes to the whole box's momentum removal.
    remove_buffer_net_force = False
    motion_correction_time = 0.0
    motion_correction_shape = "table"

    def check_scene(self, scene):
        """ValueError or TypeError naming ``region_change.target`` unless the scene's running model can take it."""
        _check_target(self.target, scene)

    def reporter(self, model):
        """The :class:`~openmm_mpc.run.region.RegionSchedule` that does this change on ``model``."""
        from openmm_mpc.run.region import RegionSchedule

        start_step = int(round(self.start / model.scene.run.time_step))
        return RegionSchedule(model, self.target, self.duration, self.interval, start_step=start_step)


class FollowAtoms(Part):
    """The region's centre kept on the minimum-image centre of mass of ``atoms``, every ``interval`` steps.

    See :class:`~openmm_mpc.run.region.RegionFollower`: a sphere follows in x, y and z, a slab in x.

    Examples
    --------
    >>> FollowAtoms(atoms=range(3), interval=5).to_dict()
    {'kind': 'follow', 'atoms': [0, 1, 2], 'interval': 5, 'remove_buffer_net_force': False, 'motion_correction_time_ps': 0.0, 'motion_correction_shape': 'table'}
    """

    tag = ("kind", "follow")

    atoms: tuple = component(_atom_indices, list, tuple, MISSING, type_text="sequence of int",
                             doc="Indices of the particles whose centre of mass the region follows")
    interval: int = integer(1, doc="MD steps between moves of the region")
    remove_buffer_net_force: bool = flag(False, doc="Subtract the buffer force's mean over the shell from each "
                                               "particle in it at every step, so that the moving buffer gives "
                                               "the solvent no net push (native backend; docs/validation.md §11)")
    motion_correction_time: float = quantity(PICOSECOND, 0.0, low=0.0,
                                             doc="τ of the buffer force's correction U = τ v·F for the region's "
                                                 "velocity v, against the drag a moving region exerts on its core's "
                                                 "fluid; 0: none (native backend; docs/validation.md §11)")
    motion_correction_shape: str = choice(MOTION_CORRECTION_SHAPES, "table",
                                          doc="The correction's field G in U = τ v·G: 'table' (the buffer "
                                              "force's F) or 'switching' (each layer's integral of F spread "
                                              "along |dw/dq|; openmm_mpc.buffer.motion_correction)")

    def check_scene(self, scene):
        """ValueError naming ``region_change.atoms`` unless every index is a particle of the scene."""
        if max(self.atoms) >= scene.n_particles:
            raise ValueError(f"region_change.atoms: indices must be below the scene's {scene.n_particles} particles, "
                             f"got {max(self.atoms)}")

    def reporter(self, model):
        """The :class:`~openmm_mpc.run.region.RegionFollower` that does this on ``model``."""
        from openmm_mpc.run.region import RegionFollower

        return RegionFollower(model, self.atoms, self.interval, start_step=0)


REGION_CHANGES = (GeometrySchedule, FollowAtoms)


def region_change_from_dict(data):
    """The part of a scene's ``[region_change]`` table (its ``kind`` picks the class)."""
    return tagged_from_dict(REGION_CHANGES, data, "region_change", None)


#: What a scene asks of its identity, from its geometry, to know which forces its model needs.
FORCE_NEEDS = ("has_lj", "has_mpc", "has_buffer", "weights_fixed")


def changed_needs(scene, geometry):
    """The first of :data:`FORCE_NEEDS` that ``geometry`` (placed in the scene's box) would change, as
    (name, now, then), or None: a running model keeps its forces, so it takes no such geometry."""
    lengths = scene.box.lengths
    placed = geometry.placed(lengths)
    for name in FORCE_NEEDS:
        method = getattr(scene.identity, name)
        now = method(scene.geometry) if name == "has_buffer" else method(scene.geometry, lengths)
        then = method(placed) if name == "has_buffer" else method(placed, lengths)
        if now != then:
            return name, now, then
    return None


def _check_target(target, scene):
    """The rules of :func:`openmm_mpc.run.region.resized_scene`, checked without building the scene."""
    geometry = scene.geometry
    if type(target) is not type(geometry):
        raise TypeError(f"region_change.target: a running model keeps its kind of geometry "
                        f"({type(geometry).__name__}); got {type(target).__name__}")
    try:
        target.check_fits(scene.box.lengths)
    except ValueError as error:
        raise ValueError(f"region_change.target: {error}") from None
    changed = changed_needs(scene, target)
    if changed is not None:
        raise ValueError(f"region_change.target: {changed[0]} would change from {changed[1]} to {changed[2]}; a "
                         "running model keeps its forces")
