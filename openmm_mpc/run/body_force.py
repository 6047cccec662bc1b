"""The reporter that applies a scene's :class:`~openmm_mpc.scene.body_force.BodyForce` in a running Simulation."""

from openmm import unit

from openmm_mpc._units import require_int
from openmm_mpc.scene.body_force import BodyForce


class BodyForceKick:
    """Reporter that kicks every particle's v_y by a τ f(x) at the steps that are multiples of ``interval``.

    The kicks fall on steps k ``interval`` (k >= 1) counted from step 0 of the run, so a resumed run
    kicks at the same steps as one that never stopped. It reads the positions and velocities from
    the Context itself, not from the state the Simulation hands its reporters, so that a collision
    done by a reporter before it at the same step (the reference backend's driver) is kept. Reporters
    after it at that step see the state from before the kick.

    Parameters
    ----------
    body_force : BodyForce
    box_lengths : sequence of float
        (L_x, L_y, L_z), nm: L_x sets the cosine's period.
    interval : int
        MD steps between kicks (>= 1).
    time_step : float
        MD step, ps; a kick stands for τ = ``interval`` × ``time_step``.

    Attributes
    ----------
    kicks : int
        Kicks done by this reporter.

    Example
    -------
    >>> kick = BodyForceKick(BodyForce(0.002, "cosine"), (11.2, 3.5, 3.5), 30, 0.01)
    >>> simulation.reporters.append(kick)  # doctest: +SKIP
    """

    def __init__(self, body_force, box_lengths, interval, time_step):
        if not isinstance(body_force, BodyForce):
            raise TypeError(f"body_force: expected a BodyForce, got {type(body_force).__name__}")
        self.body_force = body_force
        self.box_lengths = tuple(float(length) for length in box_lengths)
        self.interval = require_int(interval, "interval")
        if not time_step > 0:
            raise ValueError(f"time_step: must be > 0 ps, got {time_step!r}")
        self.elapsed = self.interval * float(time_step)
        self.kicks = 0

    @classmethod
    def for_scene(cls, scene):
        """The kick of ``scene.body_force`` at its interval (:meth:`BodyForce.kick_interval`)."""
        force = scene.body_force
        return cls(force, scene.box.lengths, force.kick_interval(scene), scene.run.time_step)

    def describeNextReport(self, simulation):
        # Positions, unwrapped, as the coupling driver asks: OpenMM then reports both in one group, in
        # the order of simulation.reporters (the driver first), so a collision it does comes first.
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False,
                "include": ["positions"]}

    def report(self, simulation, state):
        if simulation.currentStep % self.interval:
            return
        context = simulation.context
        current = context.getState(getPositions=True, getVelocities=True)
        positions = current.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        velocities = current.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        context.setVelocities(self.body_force.kick(positions, velocities, self.box_lengths, self.elapsed))
        self.kicks += 1
