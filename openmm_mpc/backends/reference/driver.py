"""The Python side of a coupled run: collisions (reference backend) and identity updates.

OpenMM's Simulation calls a reporter between integrator steps with the current state and the
Simulation itself; the driver is such a reporter, so a plain ``openmm.app.Simulation`` runs a
coupled scene. It asks for the steps at which something is due (a collision, a refresh of the
per-particle w, a random-walk update) and changes velocities or force parameters in the Context.
Reporters appended after it still see the state from before its changes at that step.
"""

import numpy as np
from openmm import unit

from openmm_mpc.backends.reference.collision import collide


class CouplingDriver:
    """Reporter that performs what is due between MD steps.

    Parameters
    ----------
    scene : Scene
    masses : numpy.ndarray
        Particle masses, amu.
    weights : numpy.ndarray
        Per-particle w currently held by the forces.
    collide_here : bool
        True for the reference backend (NumPy collision); False when a native force collides.
    weight_sinks : list
        :class:`~openmm_mpc.backends.base.WeightSink` objects that receive new w.
    atomistic : array_like of int
        Particles whose w is held at 1 whatever the identity says (a solute's); default none.
    """

    def __init__(self, scene, masses, weights, collide_here, weight_sinks, atomistic=()):
        self.atomistic = np.asarray(atomistic, dtype=np.int64)
        #: The particles that collide: all (a slice) or all but the atomistic ones.
        self.fluid = np.setdiff1d(np.arange(len(masses)), self.atomistic) if self.atomistic.size else slice(None)
        self.scene = scene
        self.masses = masses
        self.weights = np.array(weights, dtype=float)
        self.collide_here = collide_here
        self.weight_sinks = list(weight_sinks)
        self.collision_count = 0
        identity = scene.identity
        # w is renewed where something holds it per particle: a force's sink, or this driver's own
        # collision when the identity is per particle (position identity collides with w(x_cm) itself).
        holders = self.weight_sinks or (collide_here and identity.per_particle and not scene.weights_fixed)
        self.weight_interval = identity.weight_update_interval(scene.run) if holders else None
        # The thermostat's passes within one collision period (steps after a collision), from the one
        # rule SRDCollision.is_thermostat_pass (the native force's twin is tested equal to it).
        collision = scene.collision
        self.pass_offsets = ([offset for offset in range(1, collision.collision_interval)
                              if collision.is_thermostat_pass(offset)] if collide_here else [])
        self.intervals = [interval for interval in
                          (scene.collision.collision_interval if collide_here else None, self.weight_interval)
                          if interval]

    def use_scene(self, scene, context):
        """Use ``scene`` (a new geometry, :func:`openmm_mpc.run.region.set_region`) from now on.

        Where w follows from position and a force holds it per particle, w is refreshed from the new
        geometry at the current positions at once, so that the next step already uses it.
        """
        self.scene = scene
        if self.weight_sinks and not scene.identity.per_particle:
            positions = context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
            self._set_weights(scene.geometry.switching_weight(positions, scene.box.lengths), context)

    def _set_weights(self, new_weights, context):
        """Hold ``new_weights`` (the atomistic particles' set to 1) and push those that changed into every sink."""
        new_weights[self.atomistic] = 1.0
        changed = np.nonzero(new_weights != self.weights)[0]
        self.weights = new_weights
        if changed.size:
            for sink in self.weight_sinks:
                sink.update(new_weights, changed, context)

    @property
    def needed(self):
        """False when nothing is ever due (then the driver need not be attached)."""
        return bool(self.intervals or self.pass_offsets)

    def describeNextReport(self, simulation):
        step = simulation.currentStep
        candidates = [interval - step % interval for interval in self.intervals]
        if self.pass_offsets:
            n = self.scene.collision.collision_interval
            offset = step % n
            candidates += [o - offset for o in self.pass_offsets if o > offset] or [n - offset + self.pass_offsets[0]]
        return {"steps": min(candidates), "periodic": False, "include": ["positions", "velocities"]}

    def report(self, simulation, state):
        step = simulation.currentStep
        scene = self.scene
        context = simulation.context
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        # Identity updates first: a collision at this step uses the weights updated at this step,
        # as the native collision force does (it collides at the start of the next step).
        new_weights = None
        if self.weight_interval and step % self.weight_interval == 0:
            new_weights = scene.identity.next_weights(self.weights, positions, scene.geometry, scene.box.lengths,
                                                      scene.run.seed, step // self.weight_interval)
        if new_weights is not None:
            self._set_weights(new_weights, context)
        collision_step = self.collide_here and step % scene.collision.collision_interval == 0
        pass_step = self.collide_here and not collision_step and scene.collision.is_thermostat_pass(step)
        if collision_step or pass_step:
            velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
            per_particle = scene.identity.per_particle
            # A thermostat pass is keyed on the step itself, a collision on its own count (as natively).
            # Particles held atomistic (a solute's) never collide: the others collide alone, as the native
            # force does (the random numbers are keyed on cells, not particles).
            fluid = self.fluid
            new_velocities = velocities.copy()
            new_velocities[fluid], _ = collide(
                positions[fluid], velocities[fluid], self.masses[fluid], scene.box.lengths, scene.collision,
                scene.run.seed, step if pass_step else step // scene.collision.collision_interval,
                geometry=None if per_particle else scene.geometry,
                weights=self.weights[fluid] if per_particle else None, kT=scene.kT, thermostat_pass=bool(pass_step))
            context.setVelocities(new_velocities)
            if collision_step:
                self.collision_count += 1
