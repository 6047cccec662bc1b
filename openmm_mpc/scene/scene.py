"""The scene: one declarative description of a coupled LJ–MPC simulation.

A scene is built from small parts, each validated on construction from its declared fields
(:mod:`openmm_mpc.scene.spec`): the LJ fluid (:class:`~openmm_mpc.scene.parts.LennardJones`), its
state point (:class:`~openmm_mpc.scene.parts.StatePoint`), the periodic box
(:class:`~openmm_mpc.scene.parts.PeriodicBox`), the resolution geometry
(:class:`~openmm_mpc.physics.geometry.SlabGeometry` or
:class:`~openmm_mpc.physics.geometry.SphereGeometry`), the collision rule
(:class:`~openmm_mpc.physics.collision.SRDCollision`), the identity, what is run
(:class:`~openmm_mpc.scene.settings.RunSettings`) and where it executes
(:class:`~openmm_mpc.scene.settings.ExecutionSettings`). :class:`Scene` checks how the parts fit
together; its TOML form is in :mod:`openmm_mpc.scene.toml`.
"""

import dataclasses
import functools
import hashlib
import math
import os

import numpy as np

from openmm import unit

from openmm_mpc._units import BOLTZMANN, to_md
from openmm_mpc.buffer.table import check_table_acts
from openmm_mpc.physics.collision import MBSThermostat, SRDCollision, whole_cells
from openmm_mpc.physics.geometry import GEOMETRIES, SlabGeometry
from openmm_mpc.scene.region_change import REGION_CHANGES
from openmm_mpc.physics.identity import IDENTITIES, PositionIdentity
from openmm_mpc.scene.body_force import BodyForce
from openmm_mpc.scene import toml
from openmm_mpc.scene.parts import LennardJones, PeriodicBox, StatePoint
from openmm_mpc.scene.settings import (BACKENDS, EXECUTION_FIELDS, PLATFORMS, RUN_FIELDS, ExecutionSettings,
                                       RunSettings)

__all__ = ["Scene", "LennardJones", "StatePoint", "PeriodicBox", "RunSettings", "ExecutionSettings", "PLATFORMS",
           "BACKENDS", "DEFAULT_BUFFER_FORCE_TABLE"]

# The buffer-force table iterated for Scene.default(), shipped as package data.
DEFAULT_BUFFER_FORCE_TABLE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data",
                                          "default_buffer_force.csv")


def table_digest(path):
    """SHA-256 of the numbers of a buffer-force table file (header and formatting aside), or None
    if the file does not hold a table of numbers."""
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, ValueError):
        return None
    return hashlib.sha256(np.ascontiguousarray(data, dtype=float).tobytes()).hexdigest()


def _same_values(a, b):
    """Equal TOML values, floats to rounding (a file written before derived defaults were rounded still
    matches: its cutoff 0.8500000000000001 nm is 2.5 σ)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same_values(a[key], b[key]) for key in a)
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    return a == b


@functools.lru_cache(maxsize=1)
def _shipped_digest():
    return table_digest(DEFAULT_BUFFER_FORCE_TABLE)


def is_shipped_table(path):
    """Whether the file ``path`` holds the shipped table, under whatever name (compared by content)."""
    if os.path.samefile(path, DEFAULT_BUFFER_FORCE_TABLE):
        return True
    if os.path.getsize(path) > 4 * os.path.getsize(DEFAULT_BUFFER_FORCE_TABLE):
        return False  # far larger than the shipped table: not worth reading
    return table_digest(path) == _shipped_digest()


@dataclasses.dataclass(eq=True)
class Scene:
    """A complete, validated description of a coupled LJ–MPC simulation.

    Parameters
    ----------
    lennard_jones : LennardJones
    state : StatePoint
    box : PeriodicBox
    geometry : SlabGeometry or SphereGeometry
        Its centre defaults to the middle of the box; it must fit in the box (``check_fits``).
    collision : SRDCollision
    identity : PositionIdentity, ConstantIdentity or RandomWalkIdentity
        Default PositionIdentity.
    run : RunSettings
        What is run (time step, steps, seed, recording). Default RunSettings().
    execution : ExecutionSettings
        Where it executes (platform, backend, threads, Verlet skin). Default ExecutionSettings().
    buffer_force_table : str or None
        CSV file of the thermodynamic force, F(x) for a slab or the outward F(r) for a sphere (its header
        says which; written by ``python -m openmm_mpc equilibrate``), applied in the buffers from the start;
        None (default) for no force. F must be 0 where the force never acts (beyond the buffers widened by
        ``buffer_core_reach``): a value there would be dropped without a word, so it is refused.
    buffer_core_reach : float or Quantity
        How far (nm, 0 to the core's half-width or radius) the buffer force reaches into the atomistic
        core from the buffer's inner edge (a range of its own for the thermodynamic force, as in
        VOTCA's AdResS iteration); a table iterated with a reach needs the same reach. Default 0: the buffer
        only. TOML ``[buffer] core_reach_nm``.
    region_change : GeometrySchedule, FollowAtoms or None
        How the region changes during the run (:mod:`openmm_mpc.scene.region_change`): a schedule
        to a target geometry, or following a group of particles; None (default): it stays.
    solute : Solute or None
        A molecule the user brings (:class:`~openmm_mpc.solute.part.Solute`), always atomistic, placed
        at the region's centre, which it must fit inside; it needs position identity. Default None.
    body_force : BodyForce or None
        A body force on every particle along y, constant or A cos(2π x / L_x)
        (:class:`~openmm_mpc.scene.body_force.BodyForce`), applied as velocity kicks; a constant one
        is refused with a buffer (whose momentum removal would undo it). Default None.

    Examples
    --------
    >>> scene = Scene.default().replace(steps=100, backend="reference")
    >>> scene.run.steps, scene.execution.backend, scene.cells_per_edge
    (100, 'reference', (16, 5, 5))
    """

    lennard_jones: LennardJones
    state: StatePoint
    box: PeriodicBox
    geometry: object
    collision: SRDCollision
    identity: object = dataclasses.field(default_factory=PositionIdentity)
    run: RunSettings = dataclasses.field(default_factory=RunSettings)
    execution: ExecutionSettings = dataclasses.field(default_factory=ExecutionSettings)
    buffer_force_table: object = None
    buffer_core_reach: object = 0.0
    region_change: object = None
    solute: object = None
    body_force: object = None

    def __post_init__(self):
        for name, kind in (("lennard_jones", LennardJones), ("state", StatePoint), ("box", PeriodicBox),
                           ("geometry", GEOMETRIES), ("collision", SRDCollision), ("run", RunSettings),
                           ("execution", ExecutionSettings), ("identity", IDENTITIES)):
            if not isinstance(getattr(self, name), kind):
                raise TypeError(f"{name}: expected {kind}, got {type(getattr(self, name)).__name__}")
        lengths = self.box.lengths
        if self.lennard_jones.cutoff > 0.5 * min(lengths):
            raise ValueError(f"cutoff: {self.lennard_jones.cutoff} nm is larger than half the smallest box edge "
                             f"({0.5 * min(lengths)} nm); allowed: cutoff <= {0.5 * min(lengths)} nm")
        self.geometry.check_fits(lengths)
        self.geometry = self.geometry.placed(lengths)
        a = self.collision.cell_size
        for axis, length in zip("xyz", lengths if self.has_mpc else ()):  # no MPC particle: no grid to fit
            if whole_cells(length, a) is None:
                raise ValueError(f"cell_size: box {axis} = {length} nm is not a whole number of MPC cells of "
                                 f"{a} nm ({length / a:.6g} cells); choose a cell size that divides every box edge")
        if self.buffer_force_table is not None:
            if not self.has_buffer:
                raise ValueError("buffer_force_table: the scene has no buffer (needs position identity and "
                                 "buffer_width > 0)")
            from openmm_mpc.buffer.iteration import TABLE_HEADERS, table_coordinate

            self.buffer_force_table = os.path.abspath(os.fspath(self.buffer_force_table))
            if not os.path.isfile(self.buffer_force_table):
                raise ValueError(f"buffer_force_table: no such file {self.buffer_force_table}")
            wanted = self.geometry.coordinate_name
            found = table_coordinate(self.buffer_force_table)
            if found is not None and found != wanted:
                kind = "a radial table F(r)" if wanted == "r" else "a table F(x) along x"
                raise ValueError(f"buffer_force_table: {self.buffer_force_table} holds F({found}) (header "
                                 f"{TABLE_HEADERS[found]!r}); the {type(self.geometry).__name__} takes {kind} "
                                 f"(header {TABLE_HEADERS[wanted]!r}), as `openmm-mpc equilibrate` writes for it")
            if self.geometry.periodic_coordinate and is_shipped_table(self.buffer_force_table):
                self._check_shipped_table_fits()
        self._check_core_reach()
        if self.buffer_force_table is not None:  # after the reach: where the table's F is felt
            check_table_acts(self.buffer_force_table, self.geometry.placed(self.box.lengths), self.box.lengths,
                             self.buffer_core_reach)
        if self.solute is not None:
            self._check_solute()
        if self.n_particles < 2:
            raise ValueError(f"number_density: box holds {self.n_particles} particles at this density; need >= 2")
        if self.region_change is not None:
            if not isinstance(self.region_change, REGION_CHANGES):
                raise TypeError(f"region_change: expected one of {[cls.__name__ for cls in REGION_CHANGES]} or None, "
                                f"got {type(self.region_change).__name__}")
            self.region_change.check_scene(self)
        if self.body_force is not None:
            if not isinstance(self.body_force, BodyForce):
                raise TypeError(f"body_force: expected a BodyForce or None, got {type(self.body_force).__name__}")
            self.body_force.check_scene(self)

    # Derived quantities -------------------------------------------------------------------

    @property
    def n_particles(self):
        """Number of particles, round(n V)."""
        return int(round(self.state.number_density * self.box.volume))

    @property
    def cells_per_edge(self):
        return tuple(whole_cells(length, self.collision.cell_size) for length in self.box.lengths)

    @property
    def kT(self):
        """k_B T, kJ/mol."""
        return BOLTZMANN * self.state.temperature

    # What the scene needs (each answered by its identity, from the geometry and box) --------

    @property
    def has_lj(self):
        """Whether any particle can ever have w > 0 (and so feel LJ forces)."""
        return self.identity.has_lj(self.geometry, self.box.lengths)

    @property
    def has_mpc(self):
        """Whether any cell can ever have a collision probability > 0."""
        return self.identity.has_mpc(self.geometry, self.box.lengths)

    def _check_core_reach(self):
        reach = to_md(self.buffer_core_reach, unit.nanometer, "buffer_core_reach")
        inner = self.geometry.inner_distance
        if not 0.0 <= reach <= inner:
            raise ValueError(f"buffer_core_reach: must be within 0 ... {inner} nm (the core's "
                             f"{'radius' if hasattr(self.geometry, 'atomistic_radius') else 'half-width'}), got {reach} nm")
        if reach > 0.0 and not self.has_buffer:
            raise ValueError("buffer_core_reach: the scene has no buffer (needs position identity and buffer_width > 0)")
        self.buffer_core_reach = float(reach)

    @property
    def has_buffer(self):
        """Whether there is a buffer, where 0 < w < 1 follows from position."""
        return self.identity.has_buffer(self.geometry)

    @property
    def removes_buffer_net_force(self):
        """Whether the buffer force gives no net push: its region follows particles and asks for it."""
        return self.region_change is not None and self.region_change.remove_buffer_net_force

    @property
    def buffer_motion_correction_time(self):
        """τ (ps) of the buffer force's correction for the region's velocity; 0 when the region does not ask for it."""
        return 0.0 if self.region_change is None else self.region_change.motion_correction_time

    @property
    def buffer_motion_correction_shape(self):
        """The shape of that correction's field (openmm_mpc.buffer.motion_correction); 'table' by default."""
        return "table" if self.region_change is None else self.region_change.motion_correction_shape

    @property
    def weights_fixed(self):
        """Whether w never changes during the run."""
        return self.identity.weights_fixed(self.geometry, self.box.lengths)

    @property
    def fully_atomistic(self):
        """Whether every particle has w = 1 for the whole run (no MPC anywhere)."""
        return self.weights_fixed and not self.has_mpc

    @property
    def profile_bin_count(self):
        """Number of profile bins in the geometry's coordinate (x, or r in shells of equal volume):
        about σ/2 wide (across a sphere's buffer) unless the run settings say otherwise."""
        width = self.run.profile_bin_width or 0.5 * self.lennard_jones.sigma
        return self.geometry.profile_bin_count(self.box.lengths, width)

    def _check_solute(self):
        from openmm_mpc.solute.part import Solute

        if not isinstance(self.solute, Solute):
            raise TypeError(f"solute: expected a Solute or None, got {type(self.solute).__name__}")
        if self.identity.per_particle:
            raise ValueError(f"solute: needs position identity (w from the region), got {self.identity!r}")
        self.solute.check_fits(self.geometry, self.box.lengths)

    def _check_shipped_table_fits(self):
        """The shipped table was iterated for the default scene; elsewhere it would act silently wrong.

        The table is a force along x: the fluid, its state point, the slab and the box length
        along x must be the default's; the lateral edges may differ (the pressure balance the
        table makes is a bulk property).
        """
        default = Scene.default()
        changed = [name for name in ("lennard_jones", "state", "geometry")
                   if not _same_values(getattr(self, name).to_dict(), getattr(default, name).to_dict())]
        if not _same_values(self.box.x, default.box.x):
            changed.append("box x")
        if changed:
            raise ValueError(f"buffer_force_table: {self.buffer_force_table} holds the shipped table, which belongs "
                             f"to the default scene, and this scene's {', '.join(changed)} differ; use "
                             "buffer_force_table=None, or iterate a table for it with `openmm-mpc equilibrate`")

    def replace(self, **changes):
        """A copy with some parts replaced (validated again); run and execution settings by keyword too.

        ``scene.replace(steps=100, seed=3, backend="reference")`` changes run and execution settings;
        ``scene.replace(identity=...)`` a part.
        """
        unknown = set(changes) - set(self.__dataclass_fields__) - set(RUN_FIELDS) - set(EXECUTION_FIELDS)
        if unknown:
            raise TypeError(f"Scene.replace: unknown fields {sorted(unknown)}")
        for name, fields in (("run", RUN_FIELDS), ("execution", EXECUTION_FIELDS)):
            settings = {key: changes.pop(key) for key in list(changes) if key in fields}
            if settings:
                changes[name] = changes.get(name, getattr(self, name)).replace(**settings)
        return dataclasses.replace(self, **changes)

    # TOML ---------------------------------------------------------------------------------

    def to_dict(self):
        """The scene as a dict of TOML tables (see :mod:`openmm_mpc.scene.toml`)."""
        return toml.scene_to_dict(self)

    @classmethod
    def from_dict(cls, data, base_directory=None):
        """A scene from a dict of TOML tables; a relative table path is taken from ``base_directory``."""
        return cls(**toml.scene_arguments(data, base_directory))

    def to_toml(self, path=None):
        """The fully resolved scene as TOML text (MD units, named in each key); written to ``path`` if given."""
        text = toml.dumps(self.to_dict())
        if path is not None:
            with open(path, "w") as stream:
                stream.write(text)
        return text

    @classmethod
    def from_toml(cls, path):
        """Load a scene from a TOML file; missing required sections and old names raise ValueError."""
        return cls.from_dict(*toml.load(path))

    # The default --------------------------------------------------------------------------

    @classmethod
    def default(cls):
        """Argon-like LJ at ρ* = 0.79, T = 154 K, with an LJ slab in the middle of an MPC box.

        σ, ε and m of :meth:`LennardJones.argon`; the state point is the one at which the measured
        LJ D and η are on the targets D = 0.0056 nm²/ps and η = 1.74e-4 Pa s (docs/validation.md
        §2d). Box 11.376 × 3.792 × 3.792 nm (18 × 6 × 6 cells of a = 0.632 nm, 3,288 particles,
        5.07 per cell); LJ slab 2.1 nm wide with 1.4 nm buffers (>= r_c = 0.85 nm) on each side;
        MPC with Δt_MPC = 0.28 ps (28 steps of 0.01 ps) and α = 160.8°, the set that
        ``openmm-mpc match --measured --free-cell-size`` finds for the same targets, confirmed by
        pure-MPC runs (docs/validation.md §3d); MBS thermostat at T, also in the buffer cells that
        do not collide (it removes the heat of force interpolation where it is made), and on the
        buffer cells twice more between collisions, about every 0.1 ps. What each of these choices
        does to the profiles is measured in docs/validation.md §3b–§3d.
        """
        lj = LennardJones.argon()
        temperature = 154.0
        cell_size = 0.632
        return cls(lennard_jones=lj, state=StatePoint(temperature, 0.79 / lj.sigma**3),
                   box=PeriodicBox(18 * cell_size, 6 * cell_size, 6 * cell_size),
                   geometry=SlabGeometry(atomistic_width=2.1, buffer_width=1.4),
                   collision=SRDCollision(cell_size, 28, 160.8 * unit.degree,
                                          MBSThermostat(temperature, buffer_cells=True, passes_between_collisions=2)),
                   identity=PositionIdentity(), run=RunSettings(), execution=ExecutionSettings())

    @classmethod
    def formula_matched(cls):
        """The default scene as it was before the measured match: ρ* = 0.8, T = 150 K, SRD-formula MPC.

        Argon-like LJ (:meth:`LennardJones.argon`) at ρ* = 0.8 and 150 K in an 11.2 × 3.5 × 3.5 nm box
        (16 × 5 × 5 cells of a = 0.70 nm, 2,793 particles), the same slab as :meth:`default`, and the
        MPC set that the SRD formulas give for the targets at M = 7 (30 steps, α = 126.5°) with the
        same thermostat at 150 K. Its measured D and η miss the targets (docs/validation.md §1d, §2);
        it is kept because the validation runs before issue 14 and the polymer example's buffer-force
        table were made with this fluid, and because its 0.7 nm cells divide boxes of 0.7 nm multiples.

        Examples
        --------
        >>> Scene.formula_matched().collision.cell_size
        0.7
        """
        lj = LennardJones.argon()
        temperature = 150.0
        return cls.default().replace(
            state=StatePoint(temperature, 0.8 / lj.sigma**3), box=PeriodicBox(11.2, 3.5, 3.5),
            geometry=SlabGeometry(atomistic_width=2.1, buffer_width=1.4),
            collision=SRDCollision(0.7, 30, 126.5 * unit.degree,
                                   MBSThermostat(temperature, buffer_cells=True, passes_between_collisions=2)))

    @classmethod
    def default_with_buffer_force(cls):
        """The default scene with the buffer-force table iterated for it, shipped with the package.

        The table (``openmm_mpc/data/default_buffer_force.csv``) was iterated with ``openmm-mpc
        equilibrate`` on :meth:`default`, last on profiles in σ/8 bins (``--bin-width 0.0425
        --smoothing 0.04 --taper potential --long-wavelength-compressibility 0.013``); how flat it
        keeps the density and temperature is measured in docs/validation.md §3d.
        It belongs to this geometry, box and state point: iterate a new one for another scene.
        This is the scene ``openmm-mpc run`` uses when no ``--config`` is given.
        """
        return cls.default().replace(buffer_force_table=DEFAULT_BUFFER_FORCE_TABLE)
