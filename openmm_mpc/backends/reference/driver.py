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


class LJWeightSink:
    """Pushes per-particle w into the reference backend's CustomNonbondedForce (only the changed ones)."""

    def __init__(self, force):
        self.force = force

    def update(self, weights, changed, context):
        # OpenMM has no vectorised setter: the loop runs over changed particles only.
        for index in changed.tolist():
            self.force.setParticleParameters(index, [weights[index]])
        self.force.updateParametersInContext(context)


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
        Objects with ``update(weights, changed_indices, context)`` that receive new w.
    refresh_from_position : bool
        Position identity with a force that holds per-particle w: refresh it from w(x).
    """

    def __init__(self, scene, masses, weights, collide_here, weight_sinks, refresh_from_position=True):
        self.scene = scene
        self.masses = masses
        self.weights = np.array(weights, dtype=float)
        self.collide_here = collide_here
        self.weight_sinks = list(weight_sinks)
        self.collision_count = 0
        identity = scene.identity
        self.refresh_interval = None
        self.walk_interval = None
        if identity.mode == "position" and self.weight_sinks and refresh_from_position:
            self.refresh_interval = scene.run.weight_refresh_interval
        elif identity.mode == "random_walk":
            self.walk_interval = identity.update_interval
        # The thermostat's passes within one collision period (steps after a collision), from the one
        # rule SRDCollision.is_thermostat_pass (the native force's twin is tested equal to it).
        collision = scene.collision
        self.pass_offsets = ([offset for offset in range(1, collision.collision_interval)
                              if collision.is_thermostat_pass(offset)] if collide_here else [])
        self.intervals = [interval for interval in
                          (scene.collision.collision_interval if collide_here else None,
                           self.refresh_interval, self.walk_interval) if interval]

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
        if self.walk_interval and step % self.walk_interval == 0:
            new_weights = scene.identity.advance(self.weights, scene.run.seed, step // self.walk_interval)
        elif self.refresh_interval and step % self.refresh_interval == 0:
            new_weights = scene.geometry.switching_weight(positions[:, 0], scene.box.lengths[0])
        if new_weights is not None:
            changed = np.nonzero(new_weights != self.weights)[0]
            self.weights = new_weights
            if changed.size:
                for sink in self.weight_sinks:
                    sink.update(new_weights, changed, context)
        collision_step = self.collide_here and step % scene.collision.collision_interval == 0
        pass_step = self.collide_here and not collision_step and scene.collision.is_thermostat_pass(step)
        if collision_step or pass_step:
            velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
            per_position = scene.identity.mode == "position"
            # A thermostat pass is keyed on the step itself, a collision on its own count (as natively).
            new_velocities, _ = collide(
                positions, velocities, self.masses, scene.box.lengths, scene.collision, scene.run.seed,
                step if pass_step else step // scene.collision.collision_interval,
                geometry=scene.geometry if per_position else None,
                weights=None if per_position else self.weights, kT=scene.kT, thermostat_pass=bool(pass_step))
            context.setVelocities(new_velocities)
            if collision_step:
                self.collision_count += 1
