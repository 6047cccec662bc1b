"""From a scene to an OpenMM System and a ready Simulation, on a chosen backend."""

import numpy as np
import openmm
from openmm import app, unit

from openmm_mpc import builder
from openmm_mpc.backends import select_backend
from openmm_mpc.backends.reference.driver import CouplingDriver
from openmm_mpc.backends.reference.forces import plain_lj_force
from openmm_mpc.buffer.iteration import read_table
from openmm_mpc.run import region
from openmm_mpc.solute import merge

#: The platforms with a kernel for the streaming integrator.
STREAMING_PLATFORMS = ("Reference", "CPU")


class CoupledModel:
    """A scene turned into an OpenMM System, Topology and initial state.

    The model asks the scene what it needs (LJ forces, collisions, a buffer; each answered by the
    scene's identity) and the backend for each force; it does not know which backend it holds.

    Parameters
    ----------
    scene : Scene
    backend : str or None
        "auto", "reference" or "native"; None (default) takes the scene's execution.backend.

    Attributes
    ----------
    backend : str
        The backend in use, "reference" or "native".
    system : openmm.System
    topology : openmm.app.Topology
    positions, velocities : Quantity
        Initial state (nm, nm/ps).
    lj_force : openmm.Force or None
        The weighted LJ force (NonbondedForce when w ≡ 1); None when no particle can ever have w > 0.
    collision_force : openmm.Force or None
        The MPC collision force, where the backend collides in the Context (else the driver collides).
    buffer_force : BufferForceTable or None
        The tabulated buffer force; None when the scene has no buffer.
    momentum_remover : openmm.CMMotionRemover or None
        Present with the buffer force, which does not conserve momentum, unless the model streams
        (then the integrator zeroes the total momentum at every collision instead).
    streaming : bool
        Whether :meth:`integrator` is the plugin's MPCStreamingIntegrator (``run.mpc_streaming``, the
        native backend, w from a region, not fully atomistic) rather than VerletIntegrator.
    driver : CouplingDriver or None
        The reporter that must be attached to a Simulation (``attach``); None when nothing is due.
    solute_indices : numpy.ndarray of int
        The particles of the scene's solute (the first ones; empty without a solute), w ≡ 1.
    solute_system : openmm.System or None
        The solute's own forces over its particles alone (None without a solute): the streaming
        integrator evaluates them in a Context of their own rather than over all N particles.
    solute_lj_force : openmm.Force or None
        The solute–solvent LJ force where it is a force of its own (reference backend); the native
        WeightedLJForce holds those pairs itself.
    region_reporter : RegionSchedule, RegionFollower or None
        The reporter of the scene's ``region_change``, made and attached by :meth:`attach`.
    body_force_reporter : BodyForceKick or None
        The reporter that applies the scene's ``body_force`` (velocity kicks), made and attached by
        :meth:`attach`.

    Example
    -------
    >>> model = CoupledModel(Scene.default().replace(steps=10))
    >>> model.create_simulation().step(10)
    """

    def __init__(self, scene, backend=None):
        self.scene = scene
        chosen = self._backend = select_backend(scene.execution.backend if backend is None else backend)
        self.backend = chosen.name
        if scene.solute is None:
            positions, velocities = builder.initial_state(scene)
            self.masses = np.full(scene.n_particles, scene.lennard_jones.mass)
            self.topology = builder.build_topology(scene)
            self.system = builder.build_base_system(scene)
            self.solute_indices = np.arange(0)
            self.solute_system = None
        else:  # particles 0 … n−1 are the solute with its own forces, then the solvent (openmm_mpc.solute)
            composed = merge.compose(scene, cut_in_expressions=not chosen.stock_cutoff_forces)
            positions, velocities, self.masses = composed.positions, composed.velocities, composed.masses
            self.topology, self.system = composed.topology, composed.system
            self.solute_indices = composed.solute_indices
            self.solute_system = composed.own_forces
        self.positions = positions * unit.nanometer
        self.velocities = velocities * unit.nanometer / unit.picosecond
        self.initial_weights = scene.identity.initial_weights(positions, scene.geometry, scene.box.lengths,
                                                              scene.run.seed)
        self.initial_weights[self.solute_indices] = 1.0  # a solute is atomistic wherever it is
        self.streaming = bool(scene.run.mpc_streaming and chosen.streams and not scene.fully_atomistic
                              and not scene.identity.per_particle)
        sinks = []
        self.lj_force = self.collision_force = None
        self.solute_lj_force = None
        if scene.fully_atomistic and scene.solute is None:
            # w ≡ 1 for ever: plain OpenMM LJ (forces identical; the energy is not shifted at r_c).
            self.lj_force = plain_lj_force(scene.lennard_jones, scene.n_particles)
        elif scene.has_lj:
            solvent_weights = self.initial_weights.copy()
            solvent_weights[self.solute_indices] = 0.0  # the solvent's own pairs leave the solute out
            self.lj_force, sink = chosen.lj_force(scene, solvent_weights)
            sinks.append(sink)
            if scene.solute is not None:
                self.solute_lj_force, sink = chosen.solute_lj_force(scene, self.initial_weights, self.solute_indices,
                                                                    self.lj_force)
                sinks.append(sink)
        if scene.has_mpc:
            self.collision_force, sink = chosen.collision_force(scene, self.initial_weights)
            sinks.append(sink)
        for force in (self.lj_force, self.solute_lj_force, self.collision_force):
            if force is not None:
                self.system.addForce(force)

        self.buffer_force = self.momentum_remover = None
        if scene.has_buffer:
            self.buffer_force = chosen.buffer_force(scene, len(self.masses))
            if scene.buffer_force_table is not None:
                self.buffer_force.set_table(*read_table(scene.buffer_force_table,
                                                           scene.geometry.coordinate_name))
            self.system.addForce(self.buffer_force.force)
            # The buffer force is an external field: it does not conserve momentum, and the momentum it
            # gives is conserved by everything else, so a net flow builds up (and heats the fluid).
            # Removing the centre-of-mass motion every step keeps the total momentum at zero. The
            # streaming integrator does it at every collision instead: a CMMotionRemover would move
            # every particle every step (docs/theory.md, "The MPC fluid at its own time step").
            if not self.streaming:
                self.momentum_remover = openmm.CMMotionRemover(1)
                self.system.addForce(self.momentum_remover)
        driver = CouplingDriver(scene, self.masses, self.initial_weights,
                                collide_here=scene.has_mpc and chosen.collides_in_driver,
                                weight_sinks=[sink for sink in sinks if sink is not None],
                                atomistic=self.solute_indices)
        self.driver = driver if driver.needed else None
        self.region_reporter = None  # the scene's region_change, made at the first attach
        self.body_force_reporter = None  # the scene's body_force, made at the first attach

    @property
    def n_particles(self):
        """Number of particles in the System (the solute's, then the solvent's)."""
        return len(self.masses)

    @property
    def fully_atomistic(self):
        """Whether every particle has w = 1 for the whole run (no MPC anywhere)."""
        return self.scene.fully_atomistic

    def weights(self):
        """Current per-particle w as held by the driver (the initial ones when there is no driver)."""
        return self.driver.weights if self.driver is not None else self.initial_weights

    def current_weights(self, positions):
        """w of each particle: per-particle values, or w from its position (N×3, nm) where w follows position."""
        if self.scene.identity.per_particle:
            return self.weights()
        weights = self.scene.geometry.switching_weight(positions, self.scene.box.lengths)
        weights[self.solute_indices] = 1.0
        return weights

    def set_region(self, simulation, geometry):
        """Use ``geometry`` (same kind, new size or centre) in the running ``simulation`` from the next step
        on; returns the new scene. See :func:`openmm_mpc.run.region.set_region` (the buffer-force table)."""
        return region.set_region(self, simulation, geometry)

    def integrator(self):
        """A new integrator at the scene's time step: the MPCStreamingIntegrator where the model streams
        (:attr:`streaming`; it zeroes the momentum at collisions when there is a buffer), else a
        VerletIntegrator (leapfrog).

        Leapfrog evaluates forces at the start of each step, right after the driver has refreshed
        w from the same positions, so with a refresh interval of 1 the LJ force uses the exact w(x).
        The streaming integrator is leapfrog for every particle that can feel a force.
        """
        if self.streaming:
            # A solute's own forces were restricted to the solute (openmm_mpc.solute.merge): they do not
            # stop the rest of the fluid streaming, and are evaluated over the solute's particles alone.
            solute = None if self.solute_system is None else (self.solute_system, self.solute_indices)
            return self._backend.streaming_integrator(self.scene.run.time_step,
                                                      momentum_removal=self.scene.has_buffer,
                                                      foreign_forces_on_solute=self.scene.solute is not None,
                                                      solute_system=solute)
        return openmm.VerletIntegrator(self.scene.run.time_step * unit.picosecond)

    def _stop_streaming(self):
        """The every-step integration instead (a platform without the streaming kernel): VerletIntegrator
        from :meth:`integrator`, and the CMMotionRemover that comes with a buffer."""
        self.streaming = False
        if self.scene.has_buffer and self.momentum_remover is None:
            self.momentum_remover = openmm.CMMotionRemover(1)
            self.system.addForce(self.momentum_remover)

    def platform(self, name=None):
        return openmm.Platform.getPlatformByName(name or self.scene.execution.platform)

    def attach(self, simulation):
        """Make a Simulation built from this model's System run the coupling (idempotent): the driver, the
        scene's ``region_change`` (a schedule, or following a group such as a solute) and its ``body_force``."""
        if self.driver is not None and self.driver not in simulation.reporters:
            simulation.reporters.insert(0, self.driver)
        if self.scene.region_change is not None:
            # Counted from step 0 of the run (not of this process), so a resume changes it alike.
            if self.region_reporter is None:
                self.region_reporter = self.scene.region_change.reporter(self)
            if self.region_reporter not in simulation.reporters:
                self.region_reporter.attach(simulation)
        if self.scene.body_force is not None:
            if self.body_force_reporter is None:
                from openmm_mpc.run.body_force import BodyForceKick

                self.body_force_reporter = BodyForceKick.for_scene(self.scene)
            if self.body_force_reporter not in simulation.reporters:
                simulation.reporters.append(self.body_force_reporter)
        return simulation

    def properties(self, platform):
        """Platform properties from the execution settings: the CPU platform's Threads where set."""
        threads = self.scene.execution.threads
        return {"Threads": str(threads)} if threads is not None and platform.getName() == "CPU" else {}

    def create_simulation(self, platform=None, properties=None, integrator=None):
        """A plain openmm.app.Simulation with positions, velocities and the coupling driver set;
        ``properties`` default to :meth:`properties` of the platform. On a platform without the
        streaming kernel (other than Reference and CPU) the model integrates every particle every step
        (:attr:`streaming` becomes False, a CMMotionRemover joins the buffer force)."""
        platform = self.platform(platform)
        if self.streaming and platform.getName() not in STREAMING_PLATFORMS:
            self._stop_streaming()
        try:
            simulation = app.Simulation(self.topology, self.system, integrator or self.integrator(), platform,
                                        self.properties(platform) if properties is None else properties)
        except openmm.OpenMMException as error:
            if self.scene.solute is None or "agree on whether to apply a cutoff" not in str(error):
                raise
            # OpenMM's CPU and GPU platforms take nonbonded forces all with a cutoff or all without.
            raise ValueError(f"system: the solute's nonbonded force has no cutoff, and the {self.backend} backend's "
                             f"LJ has one, which the {platform.getName()} platform cannot mix; use backend='native' "
                             "or the Reference platform, or give the solute's force a cutoff") from None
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
    if scene.has_lj or scene.has_buffer:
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
