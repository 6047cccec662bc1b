"""The native (C++) backend: OpenMM forces compiled from plugin/ and wrapped with SWIG.

Three forces, each a real ``openmm.Force`` (``system.addForce`` takes them, ``XmlSerializer``
round-trips them; the proxies are registered when this module is imported):

- :func:`mpc_collision_force` → ``MPCCollisionForce``: no force; every ``collision_interval`` steps
  it performs the SRD collision of :func:`openmm_mpc.reference.collision.collide` on the Context's
  velocities (collision index = step count / interval, same Philox stream).
- :func:`buffer_force` → ``BufferForce``: tabulated F_x(x) in the slab's hybrid layers.
- :func:`weighted_lj_force` → ``WeightedLJForce``: f_ij = w_i w_j f_ij^LJ with its own neighbour list.

The factories validate their arguments here, in Python, and raise ValueError/TypeError naming the
parameter before C++ sees them. Each accepts ``openmm.unit`` quantities or bare numbers in MD units.
"""

import glob
import importlib.machinery
import numbers
import os

import numpy as np
from openmm import unit

from .._units import energy_to_md, require_int, require_positive, to_md, to_md_array

try:
    import openmm  # noqa: F401  (loads libOpenMM before the extension)

    from . import openmm_mpc_native as _native
except ImportError as error:  # not built on this machine
    # Required (OPENMM_MPC_REQUIRE_NATIVE=1, as CI sets) and built, yet it does not load (e.g. an
    # undefined symbol): that is a broken plugin, not a missing one, and must not pass unnoticed.
    # (A source checkout without the build has no extension file and still falls back.)
    if os.environ.get("OPENMM_MPC_REQUIRE_NATIVE", "") not in ("", "0") and any(
            glob.glob(os.path.join(os.path.dirname(__file__), "_openmm_mpc_native" + suffix))
            for suffix in importlib.machinery.EXTENSION_SUFFIXES):
        raise
    _native = None
    _IMPORT_ERROR = ImportError(f"the compiled extension openmm_mpc.native._openmm_mpc_native is missing or does not "
                                f"load (the optional native build failed or was skipped at install time): {error}")
else:
    _IMPORT_ERROR = None

__all__ = ["is_available", "import_error", "mpc_collision_force", "collision_force", "buffer_force",
           "weighted_lj_force", "collide", "set_particle_weights", "set_buffer_table", "as_native",
           "MPCCollisionForce", "BufferForce", "WeightedLJForce"]

if _native is not None:
    MPCCollisionForce = _native.MPCCollisionForce
    BufferForce = _native.BufferForce
    WeightedLJForce = _native.WeightedLJForce
else:
    MPCCollisionForce = BufferForce = WeightedLJForce = None

#: Default Verlet-list skin of the weighted LJ force, nm.
DEFAULT_SKIN = 0.05


def is_available():
    """True when the compiled plugin imports (with its weighted-LJ kernel)."""
    return _native is not None and bool(_native.hasWeightedLJKernel())


def import_error():
    """The ImportError that made the plugin unavailable, or None."""
    return _IMPORT_ERROR


def _require():
    if _native is None:
        raise ImportError(f"openmm_mpc.native: the compiled plugin is not available ({_IMPORT_ERROR})")


# Validation helpers ---------------------------------------------------------------------------

def _seed(seed):
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise TypeError(f"seed: expected an integer, got {type(seed).__name__}")
    seed = int(seed)
    if not 0 <= seed < 2**64:
        raise ValueError(f"seed: must be an integer in [0, 2**64), got {seed}")
    return seed


def _positive_int(value, name, what=""):
    value = require_int(value, name, what=what)
    if value > 2**31 - 1:
        raise ValueError(f"{name}: must be < 2**31, got {value!r}")
    return int(value)


def _threads(value, name="num_threads"):
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"{name}: must be an integer >= 0 (0: the platform's thread count), got {value!r}")
    return int(value)


def _weights(weights, name="weights", size=None):
    array = to_md_array(weights, unit.dimensionless, name).ravel()
    if array.size == 0:
        raise ValueError(f"{name}: must not be empty")
    if np.any(array < 0.0) or np.any(array > 1.0):
        raise ValueError(f"{name}: every weight must lie in [0, 1]")
    if size is not None and array.size != size:
        raise ValueError(f"{name}: expected {size} values (one per particle), got {array.size}")
    return np.ascontiguousarray(array, dtype=float)


def _slab(geometry, name="geometry"):
    """(center, atomistic_width, buffer_width) of a placed SlabGeometry (cos² switching)."""
    from ..geometry import SlabGeometry
    from ..switching import CosSquaredSwitching

    if not isinstance(geometry, SlabGeometry):
        raise TypeError(f"{name}: expected a SlabGeometry, got {type(geometry).__name__}")
    if geometry.center is None:
        raise ValueError(f"{name}: the slab centre is not set; pass geometry.placed(box_x)")
    if not isinstance(geometry.switching, CosSquaredSwitching):
        raise ValueError(f"{name}: the native backend implements only the cos² switching function, "
                         f"got {geometry.switching!r}")
    return float(geometry.center), float(geometry.atomistic_width), float(geometry.buffer_width)


def _weight_source(geometry, weights):
    if geometry is not None and weights is not None:
        raise ValueError("weights: give either geometry or weights, not both")
    return (None if geometry is None else _slab(geometry)), (None if weights is None else _weights(weights))


# Factories ------------------------------------------------------------------------------------

def mpc_collision_force(cell_size, collision_interval, rotation_angle, seed, *, geometry=None, weights=None,
                        temperature=None, thermostat_buffer_cells=False, thermostat_atomistic_cells=False,
                        thermostat_passes=0, num_threads=0):
    """The SRD collision as an OpenMM force.

    Parameters
    ----------
    cell_size : Quantity or float
        Cell edge a, nm (> 0). Each box edge should be a whole number of cells.
    collision_interval : int
        MD steps between collisions (>= 1); collision k happens at the start of step k·interval.
    rotation_angle : Quantity or float
        α in (0°, 180°]; a bare number is radians.
    seed : int
        Philox key, in [0, 2**64).
    geometry : SlabGeometry or None
        Placed slab (centre set): P = 1 − w(x_cm) per cell.
    weights : array-like or None
        Per-particle w in [0, 1] instead (P = 1 − mass-weighted mean w). Neither: w = 0 (pure MPC).
    temperature : Quantity or float or None
        MBS cell thermostat temperature, K (> 0); None: no thermostat.
    thermostat_buffer_cells : bool
        With the thermostat, also rescale the non-colliding cells with 0 < P < 1 (see MBSThermostat).
    thermostat_atomistic_cells : bool
        With the thermostat, also rescale the cells with P = 0 (see MBSThermostat).
    thermostat_passes : int
        Thermostat passes over those cells between collisions (see
        MBSThermostat.passes_between_collisions); default 0.
    num_threads : int
        0 (default): the CPU platform's Threads property, else all cores. Results do not depend on it.
    """
    _require()
    a = require_positive(to_md(cell_size, unit.nanometer, "cell_size"), "cell_size", " nm")
    interval = _positive_int(collision_interval, "collision_interval", " number of MD steps")
    angle = to_md(rotation_angle, unit.radian, "rotation_angle")
    if not 0.0 < angle <= np.pi * (1 + 1e-12):
        raise ValueError(f"rotation_angle: must be in (0°, 180°], got {np.degrees(angle):.6g}° "
                         "(a bare number is read as radians)")
    seed = _seed(seed)
    slab, w = _weight_source(geometry, weights)
    kelvin = None
    if temperature is not None:
        kelvin = require_positive(to_md(temperature, unit.kelvin, "temperature"), "temperature", " K")
    threads = _threads(num_threads)
    force = _native.MPCCollisionForce(a, interval, float(min(angle, np.pi)), seed)
    if slab is not None:
        force.setSlabGeometry(*slab)
    if w is not None:
        force.setParticleWeights(w)
    if kelvin is not None:
        force.setThermostat(True, kelvin)
        force.setThermostatBufferCells(bool(thermostat_buffer_cells))
        force.setThermostatAtomisticCells(bool(thermostat_atomistic_cells))
    elif thermostat_buffer_cells or thermostat_atomistic_cells or thermostat_passes:
        name = ("thermostat_buffer_cells" if thermostat_buffer_cells else
                "thermostat_atomistic_cells" if thermostat_atomistic_cells else "thermostat_passes")
        raise ValueError(f"{name}: needs a thermostat temperature")
    passes = require_int(thermostat_passes, "thermostat_passes", minimum=0)
    if passes:
        if not (thermostat_buffer_cells or thermostat_atomistic_cells):
            raise ValueError("thermostat_passes: needs thermostat_buffer_cells or thermostat_atomistic_cells")
        if passes >= interval:
            raise ValueError(f"thermostat_passes: must be below collision_interval ({interval}), got {passes}")
        force.setThermostatPasses(passes)
    force.setNumThreads(threads)
    return force


def collision_force(collision, seed, geometry=None, weights=None, num_threads=0):
    """:func:`mpc_collision_force` from an :class:`openmm_mpc.mpc.SRDCollision` (its thermostat included)."""
    from ..mpc import SRDCollision

    if not isinstance(collision, SRDCollision):
        raise TypeError(f"collision: expected SRDCollision, got {type(collision).__name__}")
    thermostat = collision.thermostat
    return mpc_collision_force(collision.cell_size, collision.collision_interval, collision.rotation_angle, seed,
                               geometry=geometry, weights=weights,
                               temperature=None if thermostat is None else thermostat.temperature,
                               thermostat_buffer_cells=thermostat is not None and thermostat.buffer_cells,
                               thermostat_atomistic_cells=thermostat is not None and thermostat.atomistic_cells,
                               thermostat_passes=0 if thermostat is None else thermostat.passes_between_collisions,
                               num_threads=num_threads)


def buffer_force(table, geometry):
    """Tabulated F_x (kJ/mol/nm) on n+1 equally spaced nodes over [0, Lx], applied where 0 < w(x) < 1.

    The node spacing follows the Context's box (h = Lx / n). A particle's energy is
    −∫₀^x F of the linear interpolant (x wrapped into [0, Lx)).
    """
    _require()
    values = _table(table)
    center, atomistic_width, buffer_width = _slab(geometry)
    return _native.BufferForce(values, center, atomistic_width, buffer_width)


def _table(table, name="table"):
    values = to_md_array(table, unit.kilojoule_per_mole / unit.nanometer, name)
    values = np.ascontiguousarray(values, dtype=float)
    if values.ndim != 1 or values.size < 2:
        raise ValueError(f"{name}: must be a 1-D array of at least 2 values, got shape {values.shape}")
    return values


def weighted_lj_force(sigma, epsilon, cutoff=None, skin=DEFAULT_SKIN, *, cap_distance=None, geometry=None,
                      weights=None, num_threads=0):
    """f_ij = w_i w_j f_ij^LJ within ``cutoff`` (default 2.5 σ), energy Σ w_i w_j (U(r) − U(r_c)).

    w comes from the placed slab ``geometry`` at the current positions at every evaluation, or from
    the per-particle ``weights``. ``epsilon`` may be a temperature (ε/k_B). ``skin`` (nm, >= 0) is the
    Verlet-list margin. Particles with w = 0 do no work. Below ``cap_distance`` (nm, in (0, cutoff);
    None, the default: no cap) the pair force is held at its value there, as in the reference force.
    """
    _require()
    if not _native.hasWeightedLJKernel():
        raise ImportError("openmm_mpc.native: this build has no weighted-LJ kernel")
    s = require_positive(to_md(sigma, unit.nanometer, "sigma"), "sigma", " nm")
    e = energy_to_md(epsilon, "epsilon")
    if not e >= 0:
        raise ValueError(f"epsilon: must be >= 0 kJ/mol, got {e}")
    rc = 2.5 * s if cutoff is None else require_positive(to_md(cutoff, unit.nanometer, "cutoff"), "cutoff", " nm")
    sk = to_md(skin, unit.nanometer, "skin")
    if sk < 0:
        raise ValueError(f"skin: must be >= 0 nm, got {sk}")
    cap = 0.0
    if cap_distance is not None:
        cap = to_md(cap_distance, unit.nanometer, "cap_distance")
        if not 0.0 < cap < rc:
            raise ValueError(f"cap_distance: must be in (0, cutoff = {rc} nm), got {cap} nm")
    slab, w = _weight_source(geometry, weights)
    threads = _threads(num_threads)
    force = _native.WeightedLJForce(s, e, rc, sk)
    force.setCapDistance(cap)
    if slab is not None:
        force.setSlabGeometry(*slab)
    elif w is not None:
        force.setParticleWeights(w)
    else:
        raise ValueError("geometry: give a placed SlabGeometry or per-particle weights")
    force.setNumThreads(threads)
    return force


# Operations on existing forces ----------------------------------------------------------------

def as_native(force):
    """The native class of a force returned as a plain ``openmm.Force`` (e.g. by XmlSerializer.deserialize
    or System.getForce); the argument itself when it is already one."""
    _require()
    for cls in (_native.MPCCollisionForce, _native.BufferForce, _native.WeightedLJForce):
        if isinstance(force, cls):
            return force
        if cls.isinstance(force):
            casted = cls.cast(force)
            casted._openmm_mpc_source = force  # a second view of the same object: keep its owner alive
            return casted
    raise TypeError(f"force: not an openmm-mpc native force ({type(force).__name__})")


def set_particle_weights(force, weights, context=None):
    """Replace the per-particle w of an MPCCollisionForce or WeightedLJForce (and push them into ``context``)."""
    force = as_native(force)
    if isinstance(force, _native.BufferForce):
        raise TypeError("force: BufferForce has no per-particle weights")
    force.setParticleWeights(_weights(weights))
    if context is not None:
        force.updateParametersInContext(context)


def set_buffer_table(force, table, context=None):
    """Replace the table of a BufferForce (and push it into ``context``)."""
    force = as_native(force)
    if not isinstance(force, _native.BufferForce):
        raise TypeError("force: expected a BufferForce")
    force.setTable(_table(table))  # any node count: the spacing follows from the box
    if context is not None:
        force.updateParametersInContext(context)


def collide(force, positions, velocities, masses, box_lengths, collision_index, weights=None, num_threads=1,
            thermostat_pass=False):
    """One collision of ``force``'s rule on arrays, without a Context.

    Returns ``(new_velocities, stats)`` with stats a dict of occupied/candidate/collided cells and
    collided particles, like :func:`openmm_mpc.reference.collision.collide`. ``weights`` overrides
    the force's per-particle weights (per-particle mode only). ``thermostat_pass``: one thermostat
    pass instead, ``collision_index`` then being the MD step (as in the reference ``collide``).
    """
    force = as_native(force)
    if not isinstance(force, _native.MPCCollisionForce):
        raise TypeError("force: expected an MPCCollisionForce")
    positions = np.ascontiguousarray(to_md_array(positions, unit.nanometer, "positions"), dtype=float)
    new_velocities = np.array(to_md_array(velocities, unit.nanometer / unit.picosecond, "velocities"),
                              dtype=float, order="C", copy=True)
    masses = np.ascontiguousarray(to_md_array(masses, unit.amu, "masses"), dtype=float)
    n = masses.shape[0] if masses.ndim == 1 else -1
    if masses.ndim != 1 or positions.shape != (n, 3) or new_velocities.shape != (n, 3):
        raise ValueError("positions: positions and velocities must have shape (N, 3) with N = len(masses)")
    box = to_md_array(box_lengths, unit.nanometer, "box_lengths").ravel()
    if box.size != 3 or np.any(box <= 0):
        raise ValueError("box_lengths: need 3 positive lengths (nm)")
    if box.min() < 0.5 * force.getCellSize():
        raise ValueError("box_lengths: each box length must hold at least one cell")
    if isinstance(collision_index, bool) or not isinstance(collision_index, numbers.Integral) or collision_index < 0:
        raise ValueError(f"collision_index: must be an integer >= 0, got {collision_index!r}")
    w = None
    if not force.usesSlabGeometry():
        w = _weights(force.getParticleWeights() if weights is None else weights, size=n)
    counts = force.collideInPlace(positions, new_velocities, masses, w, float(box[0]), float(box[1]), float(box[2]),
                                  int(collision_index), _threads(num_threads) or 1, bool(thermostat_pass))
    keys = ("occupied_cells", "candidate_cells", "collided_cells", "collided_particles")
    return new_velocities, dict(zip(keys, counts))
