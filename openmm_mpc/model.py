"""From a scene to an OpenMM System and a ready Simulation, on a chosen backend."""

import numpy as np
import openmm
from openmm import app, unit

from openmm_mpc import builder
from openmm_mpc.backends.reference.driver import CouplingDriver, LJWeightSink
from openmm_mpc.backends.native.backend import NativeWeightSink
from openmm_mpc.backends.reference.forces import BufferForce, plain_lj_force, weighted_lj_force
from openmm_mpc.buffer.iteration import read_table


def native_available():
    """True when the native plugin is built and imports."""
    try:
        from openmm_mpc.backends import native
    except ImportError:
        return False
    return native.is_available()


def resolve_backend(requested):
    if requested == "auto":
        return "native" if native_available() else "reference"
    if requested == "native" and not native_available():
        raise ValueError("backend: 'native' was requested but the native plugin is not built or does not import; "
                         "reinstall with a C++17 compiler available, or use backend='reference'")
    return requested


def scene_has_lj(scene):
    """Whether any particle of ``scene`` can ever have w > 0 (and so feel LJ forces)."""
    identity, geometry = scene.identity, scene.geometry
    if identity.mode == "position":
        return geometry.total_width > 0
    return identity.mode == "random_walk" or identity.weight > 0


def scene_has_buffer(scene):
    """Whether ``scene`` has a buffer region (position identity with a buffer of non-zero width)."""
    return scene.identity.mode == "position" and scene.geometry.buffer_width > 0


def native_lj_force(scene, weights):
    """The C++ weighted LJ force: w(x) from the slab geometry, or the given per-particle weights."""
    from openmm_mpc.backends.native import weighted_lj_force as native_weighted_lj

    lj = scene.lennard_jones
    force = native_weighted_lj(lj.sigma, lj.epsilon, lj.cutoff, scene.run.neighbor_list_skin,
                               cap_distance=lj.cap_distance, geometry=scene.geometry if weights is None else None,
                               weights=weights)
    force.setName("WeightedLennardJones")
    return force


class CoupledModel:
    """A scene turned into an OpenMM System, Topology and initial state.

    Parameters
    ----------
    scene : Scene
    backend : str or None
        "auto", "reference" or "native"; None (default) takes the scene's run.backend.

    Attributes
    ----------
    system : openmm.System
    topology : openmm.app.Topology
    positions, velocities : Quantity
        Initial state (nm, nm/ps).
    lj_force : openmm.Force or None
        The weighted LJ force (NonbondedForce when w ≡ 1); None when no particle can ever have w > 0.
    collision_force : openmm.Force or None
        Native backend: the MPC collision force (the reference backend collides in the driver).
    buffer_force : BufferForce or None
        The tabulated buffer force; None when the scene has no buffer.
    momentum_remover : openmm.CMMotionRemover or None
        Present with the buffer force, which does not conserve momentum.
    driver : CouplingDriver or None
        The reporter that must be attached to a Simulation (``attach``); None when nothing is due.
    """

    def __init__(self, scene, backend=None):
        self.scene = scene
        self.backend = resolve_backend(scene.run.backend if backend is None else backend)
        positions, velocities = builder.initial_state(scene)
        self.positions = positions * unit.nanometer
        self.velocities = velocities * unit.nanometer / unit.picosecond
        self.masses = np.full(scene.n_particles, scene.lennard_jones.mass)
        self.topology = builder.build_topology(scene)
        self.system = builder.build_base_system(scene)
        self.initial_weights = self._initial_weights(positions)

        native = self.backend == "native"
        per_position = scene.identity.mode == "position"
        sinks = []
        self.lj_force = None
        if self.fully_atomistic:
            # w ≡ 1 for ever: plain OpenMM LJ (forces identical; the energy is not shifted at r_c).
            self.lj_force = plain_lj_force(scene.lennard_jones, scene.n_particles)
        elif self.has_lj and native:
            # Position mode: the C++ force evaluates w(x) itself at every evaluation (nothing to refresh).
            self.lj_force = native_lj_force(scene, None if per_position else self.initial_weights)
            if not per_position and not self.weights_fixed:
                sinks.append(NativeWeightSink(self.lj_force))
        elif self.has_lj:
            self.lj_force = weighted_lj_force(scene.lennard_jones, self.initial_weights)
            if not self.weights_fixed:
                sinks.append(LJWeightSink(self.lj_force))
        if self.lj_force is not None:
            self.system.addForce(self.lj_force)

        self.collision_force = None
        if self.has_mpc and native:
            from openmm_mpc.backends.native import collision_force

            self.collision_force = collision_force(scene.collision, scene.run.seed,
                                                   geometry=scene.geometry if per_position else None,
                                                   weights=None if per_position else self.initial_weights)
            self.collision_force.setName("MPCCollision")
            self.system.addForce(self.collision_force)
            if scene.identity.mode == "random_walk":
                sinks.append(NativeWeightSink(self.collision_force))

        self.buffer_force = None
        self.momentum_remover = None
        if self.has_buffer:
            if native:
                from openmm_mpc.backends.native.backend import NativeBufferForce

                self.buffer_force = NativeBufferForce(scene.geometry, scene.box.lengths[0])
            else:
                self.buffer_force = BufferForce(scene.geometry, scene.box.lengths[0], scene.n_particles)
            if scene.buffer_force_table is not None:
                self.buffer_force.set_table(*read_table(scene.buffer_force_table))
            self.system.addForce(self.buffer_force.force)
            # The buffer force is an external field: it does not conserve momentum, and the momentum it
            # gives is conserved by everything else, so a net flow builds up (and heats the fluid).
            # Removing the centre-of-mass motion every step keeps the total momentum at zero.
            self.momentum_remover = openmm.CMMotionRemover(1)
            self.system.addForce(self.momentum_remover)
        driver = CouplingDriver(scene, self.masses, self.initial_weights, collide_here=self.has_mpc and not native,
                                weight_sinks=sinks, refresh_from_position=per_position and not native)
        self.driver = driver if driver.needed else None

    # What the scene needs -------------------------------------------------------------------

    def _initial_weights(self, positions):
        identity = self.scene.identity
        if identity.mode == "position":
            return self.scene.geometry.switching_weight(positions[:, 0], self.scene.box.lengths[0])
        return identity.initial_weights(self.scene.n_particles, self.scene.run.seed)

    @property
    def has_lj(self):
        """Whether any particle can have w > 0."""
        return scene_has_lj(self.scene)

    @property
    def fully_atomistic(self):
        """Whether every particle has w = 1 for the whole run (no MPC anywhere)."""
        return self.weights_fixed and not self.has_mpc

    @property
    def has_mpc(self):
        """Whether any cell can have a collision probability > 0."""
        identity, geometry = self.scene.identity, self.scene.geometry
        if identity.mode == "position":
            return geometry.atomistic_width < self.scene.box.lengths[0]
        return identity.mode == "random_walk" or identity.weight < 1

    @property
    def weights_fixed(self):
        """Whether w never changes during the run."""
        identity, geometry = self.scene.identity, self.scene.geometry
        if identity.mode == "constant":
            return True
        if identity.mode == "position":
            return geometry.total_width == 0 or geometry.atomistic_width >= self.scene.box.lengths[0]
        return False

    @property
    def has_buffer(self):
        return scene_has_buffer(self.scene)

    # Running --------------------------------------------------------------------------------

    def weights(self):
        """Current per-particle w as held by the driver (the initial ones when there is no driver)."""
        return self.driver.weights if self.driver is not None else self.initial_weights

    def current_weights(self, x):
        """w of each particle: from its x (nm) in position mode, else the per-particle values."""
        if self.scene.identity.mode == "position":
            return self.scene.geometry.switching_weight(x, self.scene.box.lengths[0])
        return self.weights()

    def integrator(self):
        """A new VerletIntegrator (leapfrog) at the scene's time step.

        Leapfrog evaluates forces at the start of each step, right after the driver has refreshed
        w from the same positions, so with a refresh interval of 1 the LJ force uses the exact w(x).
        """
        return openmm.VerletIntegrator(self.scene.run.time_step * unit.picosecond)

    def platform(self, name=None):
        return openmm.Platform.getPlatformByName(name or self.scene.run.platform)

    def attach(self, simulation):
        """Make a Simulation built from this model's System run the coupling (idempotent)."""
        if self.driver is not None and self.driver not in simulation.reporters:
            simulation.reporters.insert(0, self.driver)
        return simulation

    def create_simulation(self, platform=None, properties=None, integrator=None):
        """A plain openmm.app.Simulation with positions, velocities and the coupling driver set."""
        simulation = app.Simulation(self.topology, self.system, integrator or self.integrator(),
                                    self.platform(platform), properties or {})
        simulation.context.setPositions(self.positions)
        simulation.context.setVelocities(self.velocities)
        return self.attach(simulation)


def collision_step_scene(scene):
    """The same pure-MPC scene integrated with one MD step per collision interval.

    With no forces, leapfrog streaming is exact for any step, so a pure-MPC scene of time step Δt
    and collision interval n equals one of time step n·Δt and interval 1: the collisions happen at
    the same times with the same random numbers (the collision counter step // interval is the
    same), and only rounding differs. ``run.steps`` is divided by n.

    Raises
    ------
    ValueError
        If any particle can feel a force (an LJ region, intermediate identities, a buffer), or if
        ``run.steps`` is not a whole number of collision intervals.
    """
    if scene_has_lj(scene) or scene_has_buffer(scene):
        raise ValueError("scene: one step per collision needs a pure-MPC scene (no particle with w > 0, no buffer); "
                         "this scene has forces to integrate")
    interval = scene.collision.collision_interval
    if scene.run.steps % interval:
        raise ValueError(f"run.steps: {scene.run.steps} is not a multiple of the collision interval ({interval} steps)")
    collision = scene.collision
    thermostat = collision.thermostat
    if thermostat is not None and thermostat.passes_between_collisions:
        # Pure MPC has no buffer or LJ-region cells, so the passes would touch nothing: drop them
        # (one step per collision leaves no step between collisions for them anyway).
        thermostat = thermostat.replace(passes_between_collisions=0)
    return scene.replace(collision=collision.replace(collision_interval=1, thermostat=thermostat),
                         time_step=scene.run.time_step * interval, steps=scene.run.steps // interval)


def build_model(scene, backend=None):
    """Shorthand for :class:`CoupledModel`."""
    return CoupledModel(scene, backend)
