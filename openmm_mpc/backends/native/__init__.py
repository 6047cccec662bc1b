"""The native (C++) backend: OpenMM forces compiled from plugin/ and wrapped with SWIG.

Three forces, each a real ``openmm.Force`` (``system.addForce`` takes them, ``XmlSerializer``
round-trips them):

- :func:`collision_force` → ``MPCCollisionForce``: no force; every ``collision_interval`` steps it
  performs the SRD collision of :func:`openmm_mpc.backends.reference.collision.collide` on the
  Context's velocities (collision index = step count / interval, same Philox stream).
- :func:`buffer_force` → ``BufferForce``: tabulated F_x(x) in a slab's hybrid layers, or F(r) r̂ in a
  sphere's shell.
- :func:`weighted_lj_force` → ``WeightedLJForce``: f_ij = w_i w_j f_ij^LJ with its own neighbour list.

And one integrator, :func:`streaming_integrator` → ``MPCStreamingIntegrator``: leapfrog for the
particles that can reach a force before the next collision, straight-line streaming for the rest.

The factories take the scene's parts, which validated themselves when they were built
(:class:`~openmm_mpc.physics.collision.SRDCollision`, :class:`~openmm_mpc.scene.scene.LennardJones`,
:class:`~openmm_mpc.physics.geometry.SlabGeometry`, :class:`~openmm_mpc.physics.geometry.SphereGeometry`),
and do not validate them again.

Example
-------
>>> from openmm import unit
>>> from openmm_mpc import SRDCollision
>>> force = collision_force(SRDCollision(0.7, 30, 130 * unit.degree), seed=1)
"""

import glob
import importlib.machinery
import numbers
import os
import warnings

import numpy as np
from openmm import unit

from openmm_mpc._units import to_md, to_md_array

try:
    import openmm  # noqa: F401  (loads libOpenMM before the extension)

    from openmm_mpc.backends.native import openmm_mpc_native as _native
except ImportError as error:  # not built on this machine
    # Required (OPENMM_MPC_REQUIRE_NATIVE=1, as CI sets) and built, yet it does not load (e.g. an
    # undefined symbol): that is a broken plugin, not a missing one, and must not pass unnoticed.
    # (A source checkout without the build has no extension file and still falls back.)
    if os.environ.get("OPENMM_MPC_REQUIRE_NATIVE", "") not in ("", "0") and any(
            glob.glob(os.path.join(os.path.dirname(__file__), "_openmm_mpc_native" + suffix))
            for suffix in importlib.machinery.EXTENSION_SUFFIXES):
        raise
    _native = None
    _IMPORT_ERROR = ImportError(f"the compiled extension openmm_mpc.backends.native._openmm_mpc_native is missing or "
                                f"does not load (the optional native build failed or was skipped at install time): "
                                f"{error}")
else:
    _IMPORT_ERROR = None

__all__ = ["is_available", "import_error", "fallback_reason", "take_fallback_warning", "NativeFallbackWarning", "collision_force", "buffer_force", "weighted_lj_force", "collide",
           "set_particle_weights", "set_buffer_table", "as_native", "MPCCollisionForce", "BufferForce",
           "WeightedLJForce", "kernels_in", "MPCStreamingIntegrator", "streaming_integrator"]

if _native is not None:
    from openmm_mpc.backends.native import device as _device

    _device.load()  # registers the device kernels (OpenCL, CUDA) with their platforms, where built
    MPCCollisionForce = _native.MPCCollisionForce
    BufferForce = _native.BufferForce
    WeightedLJForce = _native.WeightedLJForce
    MPCStreamingIntegrator = _native.MPCStreamingIntegrator
else:
    MPCCollisionForce = BufferForce = WeightedLJForce = MPCStreamingIntegrator = None


class NativeFallbackWarning(UserWarning):
    """Backend "auto" runs the reference backend because the native plugin does not import."""


_fallback_warned = False


def _loaded():
    return _native is not None and bool(_native.hasWeightedLJKernel())


def fallback_reason():
    """Why backend "auto" runs the (about ten times slower) reference backend here, with the fix; None when
    the plugin loads."""
    if _loaded():
        return None
    package = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    root = os.path.dirname(package)
    if os.path.isfile(os.path.join(root, "setup.py")):
        cause = (f"openmm_mpc was imported from the source tree {package}, which holds no compiled native plugin "
                 f"({_IMPORT_ERROR})")
    else:
        cause = f"the native plugin does not import ({_IMPORT_ERROR})"
    return (f"{cause}; backend 'auto' falls back to the reference backend, which is much slower (benchmarks/README.md). Fix: install with "
            "`pip install .` (with a C++17 compiler) and run from outside the source tree, or build in place with "
            "`python setup.py build_ext --inplace`")


def take_fallback_warning():
    """The fallback warning's text, once per process (None after the first call, or when the plugin loads):
    for a caller that shows it itself (the command line prints it as its first line)."""
    global _fallback_warned
    reason = None if _fallback_warned else fallback_reason()
    _fallback_warned = _fallback_warned or reason is not None
    return reason


def is_available():
    """True when the compiled plugin imports (with its weighted-LJ kernel).

    When it does not, the first call warns (:class:`NativeFallbackWarning`) with the cause and the fix.
    """
    if _loaded():
        return True
    reason = take_fallback_warning()
    if reason is not None:
        warnings.warn(reason, NativeFallbackWarning, stacklevel=2)
    return False


def import_error():
    """The ImportError that made the plugin unavailable, or None."""
    return _IMPORT_ERROR


def _require():
    if _native is None:
        raise ImportError(f"openmm_mpc.backends.native: the compiled plugin is not available ({_IMPORT_ERROR})")


#: How each geometry (by its ``kind``) is handed to a native force: its setter and arguments.
REGION_SETTERS = {
    "slab": lambda force, g: force.setSlabGeometry(float(g.center), float(g.atomistic_width), float(g.buffer_width)),
    "sphere": lambda force, g: force.setSphereGeometry(*(float(c) for c in g.center), float(g.atomistic_radius),
                                                       float(g.buffer_width)),
}


def _set_region(force, geometry):
    """Give ``force`` the placed ``geometry`` (cos² switching); TypeError for a kind the plugin lacks."""
    try:
        setter = REGION_SETTERS[geometry.tag[1]]
    except KeyError:
        raise TypeError(f"geometry: the native backend has no {type(geometry).__name__}; "
                        f"it has {sorted(REGION_SETTERS)}") from None
    setter(force, geometry)


def _set_weight_source(force, geometry, weights):
    """w from the placed ``geometry`` (a slab or a sphere, cos² switching) or the per-particle ``weights``."""
    if geometry is not None:
        _set_region(force, geometry)
    elif weights is not None:
        force.setParticleWeights(np.ascontiguousarray(weights, dtype=float))


# Factories ------------------------------------------------------------------------------------

def collision_force(collision, seed, geometry=None, weights=None, num_threads=0):
    """The SRD collision rule ``collision`` (its thermostat included) as an OpenMM force.

    Parameters
    ----------
    collision : SRDCollision
    seed : int
        Philox key, in [0, 2**64) (validated by the run settings).
    geometry : SlabGeometry, SphereGeometry or None
        Placed geometry: P = 1 − w(r_cm) per cell, at the cell's centre of mass.
    weights : array-like or None
        Per-particle w in [0, 1] instead (P = 1 − mass-weighted mean w). Neither: w = 0 (pure MPC).
    num_threads : int
        0 (default): the CPU platform's Threads property, else all cores. Results do not depend on it.
    """
    _require()
    force = _native.MPCCollisionForce(collision.cell_size, collision.collision_interval, collision.rotation_angle,
                                      int(seed))
    _set_weight_source(force, geometry, weights)
    thermostat = collision.thermostat
    if thermostat is not None:
        force.setThermostat(True, thermostat.temperature)
        force.setThermostatPasses(thermostat.passes_between_collisions)
    for name, value in collision.flags().items():  # the force knows its options by the parts' names
        force.setOption(name, value)
    force.setNumThreads(int(num_threads))
    force.setName("MPCCollision")
    return force


def weighted_lj_force(lennard_jones, skin, geometry=None, weights=None, num_threads=0):
    """f_ij = w_i w_j f_ij^LJ of ``lennard_jones`` (its cutoff and capped core), energy Σ w_i w_j (U(r) − U(r_c)).

    w comes from the placed ``geometry`` (slab or sphere) at the current positions at every evaluation, or
    from the per-particle ``weights``. ``skin`` (nm) is the Verlet-list margin. Particles with
    w = 0 do no work.
    """
    _require()
    lj = lennard_jones
    force = _native.WeightedLJForce(lj.sigma, lj.epsilon, lj.cutoff, float(skin))
    force.setCapDistance(lj.cap_distance)
    _set_weight_source(force, geometry, weights)
    force.setNumThreads(int(num_threads))
    force.setName("WeightedLennardJones")
    return force


def buffer_force(table, geometry, remove_net_force=False, core_reach=0.0):
    """Tabulated F (kJ/mol/nm) on n+1 equally spaced nodes, applied where 0 < w < 1.

    A slab: F_x(x) over [0, Lx] (h = Lx / n from the Context's box); a particle's energy is
    −∫₀^x F of the linear interpolant (x wrapped into [0, Lx)). A sphere: F(r) along r̂ over
    [0, L_min/2] (h = L_min / 2n); the energy is −∫₀^q F with q = r clamped to the shell.
    With ``remove_net_force`` (default False) the mean force over the layer's particles is
    subtracted from each of them at every evaluation (no net push; the energy stays the table's).
    With ``core_reach`` (nm, default 0) the layer reaches that far into the core (``setCoreReach``).
    """
    _require()
    force = _native.BufferForce(np.ascontiguousarray(table, dtype=float), 0.0, 0.0, 0.0)
    force.setRemoveNetForce(bool(remove_net_force))
    force.setCoreReach(float(core_reach))
    _set_region(force, geometry)
    force.setName("BufferForce")
    return force


def streaming_integrator(time_step, momentum_removal=False, reach_margin=0.01, debug_checks=False,
                         foreign_forces_on_solute=False, solute_system=None):
    """An ``MPCStreamingIntegrator``: the region and the collision schedule come from the System's plugin forces.

    Parameters
    ----------
    time_step : float or Quantity
        MD time step (ps), > 0.
    momentum_removal : bool
        Zero the total momentum at every collision step (what the buffer force needs). Default False.
    reach_margin : float or Quantity
        Clearance (nm, >= 0) an inactive particle keeps beyond |v| times the time to the next
        collision. Default 0.01 nm.
    debug_checks : bool
        Count, at every step, inactive particles where a force acts (``getNumViolations``); O(N) a step.
    foreign_forces_on_solute : bool
        The System's forces other than the plugin's act only on the WeightedLJForce's solute (as
        :func:`openmm_mpc.solvate` makes a solute's own forces): they are evaluated for the solute,
        which is integrated at every step, and the rest of the fluid still streams. Default False
        (such a force makes every particle integrated at every step).
    solute_system : tuple (openmm.System, sequence of int) or None
        With ``foreign_forces_on_solute``: the solute's own forces as a System of its particles alone,
        and the Context particle of each of its particles. The integrator evaluates them in a private
        Context of those particles instead of through the Context (whose every evaluation costs in
        proportion to all N), after checking once that both give the same forces
        (``usesSoluteContext`` says whether it does). Default None.

    Raises
    ------
    ValueError
        If ``time_step`` is not > 0, ``reach_margin`` is negative, or ``solute_system``'s particles are
        not one distinct index >= 0 per particle of its System.
    TypeError
        If a flag is not a bool, or ``solute_system`` is not a (System, indices) pair.
    """
    _require()
    dt = float(to_md(time_step, unit.picosecond, "time_step"))
    margin = float(to_md(reach_margin, unit.nanometer, "reach_margin"))
    if not dt > 0 or not np.isfinite(dt):
        raise ValueError(f"time_step: must be a finite time > 0 ps, got {dt!r}")
    if not margin >= 0 or not np.isfinite(margin):
        raise ValueError(f"reach_margin: must be a finite length >= 0 nm, got {margin!r}")
    for name, value in (("momentum_removal", momentum_removal), ("debug_checks", debug_checks),
                        ("foreign_forces_on_solute", foreign_forces_on_solute)):
        if not isinstance(value, bool):
            raise TypeError(f"{name}: expected True or False, got {value!r}")
    integrator = _native.MPCStreamingIntegrator(dt)
    integrator.setReachMargin(margin)
    integrator.setMomentumRemoval(momentum_removal)
    integrator.setDebugChecks(debug_checks)
    integrator.setForeignForcesOnSolute(foreign_forces_on_solute)
    if solute_system is not None:
        if not (isinstance(solute_system, tuple) and len(solute_system) == 2
                and isinstance(solute_system[0], openmm.System)):
            raise TypeError(f"solute_system: expected a (System, particle indices) pair, got {solute_system!r}")
        system, particles = solute_system
        particles = [int(i) for i in np.asarray(particles, dtype=np.int64).ravel()]
        if len(particles) != system.getNumParticles() or len(set(particles)) != len(particles) or min(particles, default=0) < 0:
            raise ValueError(f"solute_system: needs one distinct particle index >= 0 per particle of its System "
                             f"({system.getNumParticles()}), got {len(particles)} indices")
        integrator.setSoluteSystem(system, particles)
    return integrator


# Operations on existing forces ----------------------------------------------------------------

def as_native(force):
    """The native class of a force (or of the streaming integrator) returned as a plain ``openmm.Force``
    or ``openmm.Integrator`` (e.g. by XmlSerializer.deserialize or System.getForce); the argument itself
    when it is already one."""
    _require()
    if isinstance(force, openmm.Integrator):
        cls = _native.MPCStreamingIntegrator
        if isinstance(force, cls):
            return force
        if cls.isinstance(force):
            casted = cls.cast(force)
            casted._openmm_mpc_source = force
            return casted
        raise TypeError(f"integrator: not an openmm-mpc native integrator ({type(force).__name__})")
    for cls in (_native.MPCCollisionForce, _native.BufferForce, _native.WeightedLJForce):
        if isinstance(force, cls):
            return force
        if cls.isinstance(force):
            casted = cls.cast(force)
            casted._openmm_mpc_source = force  # a second view of the same object: keep its owner alive
            return casted
    raise TypeError(f"force: not an openmm-mpc native force ({type(force).__name__})")


def kernels_in(context):
    """{force name: the kernel that runs it} for the native forces of ``context``'s System (each
    force's ``getKernelName``), e.g. on OpenCL {"MPCCollision": "common-compute collision kernel
    (single precision, double arithmetic)", "WeightedLennardJones": "common-compute weighted LJ
    kernel (single precision, float arithmetic)", ...}; empty without the plugin."""
    if _native is None:
        return {}
    kernels = {}
    for force in context.getSystem().getForces():
        try:
            native_force = as_native(force)
        except TypeError:
            continue
        kernels[force.getName()] = native_force.getKernelName(context)
    return kernels


def set_particle_weights(force, weights, context=None):
    """Replace the per-particle w of an MPCCollisionForce or WeightedLJForce (and push them into ``context``)."""
    force = as_native(force)
    force.setParticleWeights(np.ascontiguousarray(weights, dtype=float))
    if context is not None:
        force.updateParametersInContext(context)


def set_buffer_table(force, table, context=None):
    """Replace the table of a BufferForce (and push it into ``context``)."""
    force = as_native(force)
    force.setTable(np.ascontiguousarray(table, dtype=float))  # any node count: the spacing follows from the box
    if context is not None:
        force.updateParametersInContext(context)


def collide(force, positions, velocities, masses, box_lengths, collision_index, weights=None, num_threads=1,
            thermostat_pass=False):
    """One collision of ``force``'s rule on arrays, without a Context (for tests and benchmarks).

    Returns ``(new_velocities, stats)`` with stats a dict of occupied/candidate/collided cells and
    collided particles, like :func:`openmm_mpc.backends.reference.collision.collide`. ``weights``
    overrides the force's per-particle weights (per-particle mode only). ``thermostat_pass``: one
    thermostat pass instead, ``collision_index`` then being the MD step (as in the reference).
    """
    force = as_native(force)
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
    if isinstance(collision_index, bool) or not isinstance(collision_index, numbers.Integral) or collision_index < 0:
        raise ValueError(f"collision_index: must be an integer >= 0, got {collision_index!r}")
    w = None
    if not force.usesGeometry():
        w = np.ascontiguousarray(force.getParticleWeights() if weights is None else weights, dtype=float)
        if w.size != n:
            raise ValueError(f"weights: expected {n} values (one per particle), got {w.size}")
    counts = force.collideInPlace(positions, new_velocities, masses, w, float(box[0]), float(box[1]), float(box[2]),
                                  int(collision_index), int(num_threads) or 1, bool(thermostat_pass))
    keys = ("occupied_cells", "candidate_cells", "collided_cells", "collided_particles")
    return new_velocities, dict(zip(keys, counts))
