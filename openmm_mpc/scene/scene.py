"""The scene: one declarative description of a coupled LJ–MPC simulation.

A scene is built from small parts, each validated in its own constructor: the LJ fluid
(:class:`LennardJones`), its state point (:class:`StatePoint`), the periodic box
(:class:`PeriodicBox`), the resolution geometry (:class:`~openmm_mpc.physics.geometry.SlabGeometry`),
the collision rule (:class:`~openmm_mpc.physics.collision.SRDCollision`), the identity mode and the run
settings (:class:`RunSettings`). :class:`Scene` checks how the parts fit together.
"""

import dataclasses
import numbers
import os
import tomllib

import numpy as np
import tomli_w
from openmm import unit

from openmm_mpc._units import BOLTZMANN, energy_to_md, require_int, require_positive, to_md
from openmm_mpc.physics.geometry import SlabGeometry, geometry_from_dict
from openmm_mpc.physics.identity import ConstantIdentity, PositionIdentity, RandomWalkIdentity, identity_from_dict
from openmm_mpc.physics.collision import MBSThermostat, SRDCollision

PLATFORMS = ("Reference", "CPU", "CUDA", "OpenCL", "HIP")
BACKENDS = ("auto", "reference", "native")
# The buffer-force table iterated for Scene.default(), shipped as package data.
DEFAULT_BUFFER_FORCE_TABLE = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data", "default_buffer_force.csv")


class LennardJones:
    """Lennard-Jones fluid: U(r) = 4ε[(σ/r)¹² − (σ/r)⁶], truncated and shifted at ``cutoff``.

    Parameters
    ----------
    sigma : Quantity or float
        σ, nm (> 0).
    epsilon : Quantity or float
        ε, kJ/mol (> 0); a quantity in K is read as ε/k_B.
    mass : Quantity or float
        Particle mass, amu (> 0).
    cutoff : Quantity or float or None
        r_c, nm (> 0); default None means 2.5 σ.
    cap_distance : Quantity or float or None
        Below this distance the pair force is held at its value there (the potential continues
        linearly), so point-like MPC particles that overlap when they enter the buffer are pushed
        apart by a bounded force, nm; default None means 0.8 σ, where U = 43 ε, a distance the LJ
        liquid never reaches at the state points of interest. Must be in (0, cutoff).
    """

    def __init__(self, sigma, epsilon, mass, cutoff=None, cap_distance=None):
        self.sigma = require_positive(to_md(sigma, unit.nanometer, "sigma"), "sigma", " nm")
        self.epsilon = require_positive(energy_to_md(epsilon, "epsilon"), "epsilon", " kJ/mol")
        self.mass = require_positive(to_md(mass, unit.amu, "mass"), "mass", " amu")
        self.cutoff = 2.5 * self.sigma if cutoff is None else require_positive(
            to_md(cutoff, unit.nanometer, "cutoff"), "cutoff", " nm")
        self.cap_distance = 0.8 * self.sigma if cap_distance is None else to_md(cap_distance, unit.nanometer,
                                                                                 "cap_distance")
        if not 0.0 < self.cap_distance < self.cutoff:
            raise ValueError(f"cap_distance: must be in (0, cutoff = {self.cutoff} nm), got {self.cap_distance} nm")

    @classmethod
    def argon(cls):
        """Argon-like LJ: σ = 0.34 nm, ε/k_B = 120 K, m = 39.948 amu, r_c = 2.5 σ."""
        return cls(0.34 * unit.nanometer, 120.0 * unit.kelvin, 39.948 * unit.amu)

    def to_dict(self):
        return {"sigma_nm": self.sigma, "epsilon_kJ_per_mol": self.epsilon, "mass_amu": self.mass,
                "cutoff_nm": self.cutoff, "cap_distance_nm": self.cap_distance}

    @classmethod
    def from_dict(cls, data):
        return cls(*_take(data, "lennard_jones", ("sigma_nm", "epsilon_kJ_per_mol", "mass_amu"),
                         ("cutoff_nm", "cap_distance_nm")))

    def __eq__(self, other):
        return isinstance(other, LennardJones) and other.to_dict() == self.to_dict()

    def __repr__(self):
        return (f"LennardJones(sigma={self.sigma} nm, epsilon={self.epsilon} kJ/mol, mass={self.mass} amu, "
                f"cutoff={self.cutoff} nm, cap_distance={self.cap_distance} nm)")


class StatePoint:
    """Temperature and number density shared by both descriptions of the fluid.

    Parameters
    ----------
    temperature : Quantity or float
        T, K (> 0).
    number_density : Quantity or float
        n, particles per nm³ (> 0).
    """

    def __init__(self, temperature, number_density):
        self.temperature = require_positive(to_md(temperature, unit.kelvin, "temperature"), "temperature", " K")
        self.number_density = require_positive(
            to_md(number_density, unit.nanometer**-3, "number_density"), "number_density", " nm^-3")

    def to_dict(self):
        return {"temperature_K": self.temperature, "number_density_per_nm3": self.number_density}

    @classmethod
    def from_dict(cls, data):
        return cls(*_take(data, "state", ("temperature_K", "number_density_per_nm3")))

    def __eq__(self, other):
        return isinstance(other, StatePoint) and other.to_dict() == self.to_dict()

    def __repr__(self):
        return f"StatePoint(temperature={self.temperature} K, number_density={self.number_density} nm^-3)"


class PeriodicBox:
    """Rectangular periodic box.

    Parameters
    ----------
    x, y, z : Quantity or float
        Edge lengths, nm (> 0).
    """

    def __init__(self, x, y, z):
        self.lengths = tuple(require_positive(to_md(value, unit.nanometer, f"box {axis}"), f"box {axis}", " nm")
                             for axis, value in zip("xyz", (x, y, z)))

    @property
    def volume(self):
        return float(np.prod(self.lengths))

    def to_dict(self):
        return {"x_nm": self.lengths[0], "y_nm": self.lengths[1], "z_nm": self.lengths[2]}

    @classmethod
    def from_dict(cls, data):
        return cls(*_take(data, "box", ("x_nm", "y_nm", "z_nm")))

    def __eq__(self, other):
        return isinstance(other, PeriodicBox) and other.lengths == self.lengths

    def __repr__(self):
        return "PeriodicBox(x={}, y={}, z={}) nm".format(*self.lengths)


class RunSettings:
    """How the scene is run.

    Parameters
    ----------
    time_step : Quantity or float
        MD time step, ps (> 0). Default 0.01 ps.
    steps : int
        MD steps for ``python -m openmm_mpc run``. Default 5000.
    seed : int
        Random seed in [0, 2⁶⁴) for initial conditions and every stochastic process. Default 2024.
    platform : str
        OpenMM platform: one of ``PLATFORMS``. Default "CPU".
    backend : str
        "auto" (native where it is built, else reference), "reference" or "native". Default "auto".
    weight_refresh_interval : int
        Reference backend: MD steps between refreshes of the per-particle w used by the
        LJ force (1 = exact every step). Default 1.
    report_interval : int
        MD steps between trajectory frames and profile samples. Default 100.
    profile_bin_width : Quantity or float or None
        Width of the bins along x for profiles, nm; None (default) means about σ/2.
    neighbor_list_skin : Quantity or float
        Native backend: the weighted LJ force's Verlet list holds pairs within cutoff + skin and is
        rebuilt when a particle has moved skin/2, nm (>= 0). A speed knob only: the forces do not
        depend on it. Default 0.05 nm.
    """

    def __init__(self, time_step=0.01, steps=5000, seed=2024, platform="CPU", backend="auto",
                 weight_refresh_interval=1, report_interval=100, profile_bin_width=None, neighbor_list_skin=0.05):
        self.time_step = require_positive(to_md(time_step, unit.picosecond, "time_step"), "time_step", " ps")
        self.steps = require_int(steps, "steps", minimum=0)
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= seed < 2**64:
            raise ValueError(f"seed: must be an integer in [0, 2**64), got {seed!r}")
        self.seed = int(seed)
        if platform not in PLATFORMS:
            raise ValueError(f"platform: unknown platform {platform!r}; allowed: {list(PLATFORMS)}")
        self.platform = platform
        if backend not in BACKENDS:
            raise ValueError(f"backend: unknown backend {backend!r}; allowed: {list(BACKENDS)}")
        self.backend = backend
        self.weight_refresh_interval = require_int(weight_refresh_interval, "weight_refresh_interval")
        self.report_interval = require_int(report_interval, "report_interval")
        self.profile_bin_width = None if profile_bin_width is None else require_positive(
            to_md(profile_bin_width, unit.nanometer, "profile_bin_width"), "profile_bin_width", " nm")
        self.neighbor_list_skin = to_md(neighbor_list_skin, unit.nanometer, "neighbor_list_skin")
        if not self.neighbor_list_skin >= 0:
            raise ValueError(f"neighbor_list_skin: must be >= 0 nm, got {self.neighbor_list_skin}")

    def to_dict(self):
        data = {"time_step_ps": self.time_step, "steps": self.steps, "seed": self.seed, "platform": self.platform,
                "backend": self.backend, "weight_refresh_interval": self.weight_refresh_interval,
                "report_interval": self.report_interval, "neighbor_list_skin_nm": self.neighbor_list_skin}
        if self.profile_bin_width is not None:
            data["profile_bin_width_nm"] = self.profile_bin_width
        return data

    @classmethod
    def from_dict(cls, data):
        data = dict(data)
        names = {"time_step_ps": "time_step", "profile_bin_width_nm": "profile_bin_width",
                 "neighbor_list_skin_nm": "neighbor_list_skin"}
        unknown = set(data) - set(cls().to_dict()) - {"profile_bin_width_nm"}
        if unknown:
            raise ValueError(f"run: unknown keys {sorted(unknown)}")
        return cls(**{names.get(key, key): value for key, value in data.items()})

    def __eq__(self, other):
        return isinstance(other, RunSettings) and other.to_dict() == self.to_dict()


@dataclasses.dataclass(eq=True)
class Scene:
    """A complete, validated description of a coupled LJ–MPC simulation.

    Parameters
    ----------
    lennard_jones : LennardJones
    state : StatePoint
    box : PeriodicBox
    geometry : SlabGeometry
        Its centre defaults to the middle of the box.
    collision : SRDCollision
    identity : PositionIdentity, ConstantIdentity or RandomWalkIdentity
        Default PositionIdentity.
    run : RunSettings
        Default RunSettings().
    buffer_force_table : str or None
        CSV file of the thermodynamic force F(x) (written by ``python -m openmm_mpc equilibrate``),
        applied in the buffers from the start; None (default) for no force.
    """

    lennard_jones: LennardJones
    state: StatePoint
    box: PeriodicBox
    geometry: SlabGeometry
    collision: SRDCollision
    identity: object = dataclasses.field(default_factory=PositionIdentity)
    run: RunSettings = dataclasses.field(default_factory=RunSettings)
    buffer_force_table: object = None

    def __post_init__(self):
        for name, kind in (("lennard_jones", LennardJones), ("state", StatePoint), ("box", PeriodicBox),
                           ("geometry", SlabGeometry), ("collision", SRDCollision), ("run", RunSettings),
                           ("identity", (PositionIdentity, ConstantIdentity, RandomWalkIdentity))):
            if not isinstance(getattr(self, name), kind):
                raise TypeError(f"{name}: expected {kind}, got {type(getattr(self, name)).__name__}")
        lengths = self.box.lengths
        if self.lennard_jones.cutoff > 0.5 * min(lengths):
            raise ValueError(f"cutoff: {self.lennard_jones.cutoff} nm is larger than half the smallest box edge "
                             f"({0.5 * min(lengths)} nm); allowed: cutoff <= {0.5 * min(lengths)} nm")
        if self.geometry.total_width > lengths[0] * (1 + 1e-12):
            raise ValueError(f"geometry: atomistic_width + 2 buffer_width = {self.geometry.total_width} nm is wider "
                             f"than the box along x ({lengths[0]} nm)")
        self.geometry = self.geometry.placed(lengths[0])
        a = self.collision.cell_size
        for axis, length in zip("xyz", lengths):
            cells = length / a
            if abs(cells - round(cells)) > 1e-6 * max(1.0, cells) or round(cells) < 1:
                raise ValueError(f"cell_size: box {axis} = {length} nm is not a whole number of MPC cells of "
                                 f"{a} nm ({cells:.6g} cells); choose a cell size that divides every box edge")
        if self.buffer_force_table is not None:
            if not self.has_buffer:
                raise ValueError("buffer_force_table: the scene has no buffer (needs position identity and "
                                 "buffer_width > 0)")
            self.buffer_force_table = os.path.abspath(os.fspath(self.buffer_force_table))
            if not os.path.isfile(self.buffer_force_table):
                raise ValueError(f"buffer_force_table: no such file {self.buffer_force_table}")
            if os.path.samefile(self.buffer_force_table, DEFAULT_BUFFER_FORCE_TABLE):
                self._check_shipped_table_fits()
        if self.n_particles < 2:
            raise ValueError(f"number_density: box holds {self.n_particles} particles at this density; need >= 2")

    # Derived quantities -------------------------------------------------------------------

    @property
    def n_particles(self):
        """Number of particles, round(n V)."""
        return int(round(self.state.number_density * self.box.volume))

    @property
    def cells_per_edge(self):
        return tuple(int(round(length / self.collision.cell_size)) for length in self.box.lengths)

    @property
    def kT(self):
        """k_B T, kJ/mol."""
        return BOLTZMANN * self.state.temperature

    # What the scene needs (each answered by its identity, from the geometry and box) --------

    @property
    def has_lj(self):
        """Whether any particle can ever have w > 0 (and so feel LJ forces)."""
        return self.identity.has_lj(self.geometry, self.box.lengths[0])

    @property
    def has_mpc(self):
        """Whether any cell can ever have a collision probability > 0."""
        return self.identity.has_mpc(self.geometry, self.box.lengths[0])

    @property
    def has_buffer(self):
        """Whether there is a buffer, where 0 < w < 1 follows from position."""
        return self.identity.has_buffer(self.geometry)

    @property
    def weights_fixed(self):
        """Whether w never changes during the run."""
        return self.identity.weights_fixed(self.geometry, self.box.lengths[0])

    @property
    def fully_atomistic(self):
        """Whether every particle has w = 1 for the whole run (no MPC anywhere)."""
        return self.weights_fixed and not self.has_mpc

    @property
    def profile_bin_count(self):
        """Number of x bins for profiles: bins of about σ/2 unless the run settings say otherwise."""
        width = self.run.profile_bin_width or 0.5 * self.lennard_jones.sigma
        return max(1, int(round(self.box.lengths[0] / width)))

    def _check_shipped_table_fits(self):
        """The shipped table was iterated for the default scene; elsewhere it would act silently wrong."""
        default = Scene.default()
        changed = [name for name in ("lennard_jones", "state", "box", "geometry")
                   if getattr(self, name) != getattr(default, name)]
        if changed:
            raise ValueError(f"buffer_force_table: the shipped table belongs to the default scene, and this scene's "
                             f"{', '.join(changed)} differ; use buffer_force_table=None, or iterate a table for it "
                             "with `openmm-mpc equilibrate`")

    def replace(self, **changes):
        """A copy with some parts replaced (validated again); run settings by keyword too.

        ``scene.replace(steps=100, seed=3)`` changes run settings; ``scene.replace(identity=...)`` a part.
        """
        run_keys = set(RunSettings().to_dict()) | {"time_step", "profile_bin_width", "neighbor_list_skin"}
        run_changes = {key: changes.pop(key) for key in list(changes) if key in run_keys}
        if run_changes:
            current = RunSettings.from_dict(self.run.to_dict()).__dict__
            current.update(run_changes)
            changes["run"] = RunSettings(**current)
        return dataclasses.replace(self, **changes)

    # TOML ---------------------------------------------------------------------------------

    def to_dict(self):
        data = {"lennard_jones": self.lennard_jones.to_dict(), "state": self.state.to_dict(),
                "box": self.box.to_dict(), "geometry": self.geometry.to_dict(), "mpc": self.collision.to_dict(),
                "identity": self.identity.to_dict(), "run": self.run.to_dict()}
        if self.buffer_force_table is not None:
            data["buffer"] = {"table": self.buffer_force_table}
        return data

    @classmethod
    def from_dict(cls, data, base_directory=None):
        """A scene from a dict of TOML sections; a relative table path is taken from ``base_directory``."""
        sections = {"lennard_jones", "state", "box", "geometry", "mpc", "identity", "run", "buffer"}
        unknown = set(data) - sections
        if unknown:
            raise ValueError(f"scene: unknown sections {sorted(unknown)}; allowed: {sorted(sections)}")
        missing = {"lennard_jones", "state", "box", "geometry", "mpc"} - set(data)
        if missing:
            raise ValueError(f"scene: missing sections {sorted(missing)}")
        state = StatePoint.from_dict(data["state"])
        return cls(lennard_jones=LennardJones.from_dict(data["lennard_jones"]), state=state,
                   box=PeriodicBox.from_dict(data["box"]), geometry=geometry_from_dict(data["geometry"]),
                   collision=SRDCollision.from_dict(data["mpc"], state.temperature),
                   identity=identity_from_dict(data.get("identity", {})), run=RunSettings.from_dict(data.get("run", {})),
                   buffer_force_table=_table_path(data.get("buffer", {}), base_directory))

    def to_toml(self, path=None):
        """The fully resolved scene as TOML text (MD units, named in each key); written to ``path`` if given."""
        text = "# openmm-mpc scene; units are in the key names (OpenMM MD units)\n" + tomli_w.dumps(self.to_dict())
        if path is not None:
            with open(path, "w") as stream:
                stream.write(text)
        return text

    @classmethod
    def from_toml(cls, path):
        """Load a scene from a TOML file; sections missing from the file raise ValueError."""
        with open(path, "rb") as stream:
            return cls.from_dict(tomllib.load(stream), os.path.dirname(os.path.abspath(path)))

    # The default --------------------------------------------------------------------------

    @classmethod
    def default(cls):
        """Argon-like LJ at ρ* = 0.8, T = 150 K, with an LJ slab in the middle of an MPC box.

        Box 11.2 × 3.5 × 3.5 nm (16 × 5 × 5 cells of a = 0.70 nm, 2,793 particles, 6.98 per
        cell); LJ slab 2.1 nm wide with 1.4 nm buffers (>= r_c = 0.85 nm) on each side; MPC
        with Δt_MPC = 0.30 ps (30 steps of 0.01 ps) and α = 126.5°, the M = 7 solution of the SRD
        formulas (docs/theory.md §6.2) for the targets D = 0.0056 nm²/ps and η = 1.74e-4 Pa s;
        MBS thermostat at T, also in the buffer cells that do not collide (it removes the heat of
        force interpolation where it is made), and on the buffer cells twice more between
        collisions, every 0.1 ps. What each of these choices does to the profiles is measured in
        docs/validation.md §3b and §3c.
        """
        lj = LennardJones.argon()
        temperature = 150.0
        return cls(lennard_jones=lj, state=StatePoint(temperature, 0.8 / lj.sigma**3),
                   box=PeriodicBox(11.2, 3.5, 3.5),
                   geometry=SlabGeometry(atomistic_width=2.1, buffer_width=1.4),
                   collision=SRDCollision(0.7, 30, 126.5 * unit.degree,
                                          MBSThermostat(temperature, buffer_cells=True, passes_between_collisions=2)),
                   identity=PositionIdentity(), run=RunSettings())

    @classmethod
    def default_with_buffer_force(cls):
        """The default scene with the buffer-force table iterated for it, shipped with the package.

        The table (``openmm_mpc/data/default_buffer_force.csv``) was iterated with ``openmm-mpc
        equilibrate --smoothing 0.1 --edge-taper 0.1`` on :meth:`default`; how flat it keeps the
        density and temperature is measured in docs/validation.md §3b and §3c.
        It belongs to this geometry, box and state point: iterate a new one for another scene.
        This is the scene ``openmm-mpc run`` uses when no ``--config`` is given.
        """
        return cls.default().replace(buffer_force_table=DEFAULT_BUFFER_FORCE_TABLE)


def _table_path(section, base_directory):
    section = dict(section)
    table = section.pop("table", None)
    if section:
        raise ValueError(f"buffer: unknown keys {sorted(section)}; allowed: ['table']")
    if table is None:
        return None
    if not isinstance(table, str):
        raise ValueError(f"buffer.table: must be a file path string, got {table!r}")
    return table if os.path.isabs(table) or base_directory is None else os.path.join(base_directory, table)


def _take(data, section, required, optional=()):
    data = dict(data)
    values = []
    for key in required:
        if key not in data:
            raise ValueError(f"{section}: missing key {key!r}")
        values.append(data.pop(key))
    values += [data.pop(key, None) for key in optional]
    if data:
        raise ValueError(f"{section}: unknown keys {sorted(data)}; allowed: {list(required) + list(optional)}")
    return values
