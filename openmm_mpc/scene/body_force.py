"""A body force on the fluid: every particle accelerated along y, uniformly or as A cos(2π x / L_x).

The force is applied as a velocity kick every ``interval`` MD steps, Δv_y = a τ f(x) with τ the
time between kicks (``interval`` times the MD step) and f = 1 (``profile = "constant"``) or
f = cos(2π x / L_x) (``"cosine"``): the impulse of a force m a f(x) over τ, the same for every
mass. It is the periodic-forcing kick of :mod:`openmm_mpc.transport.campaigns.shear` (which uses
:meth:`BodyForce.kick`), declared in the scene and done in a running Simulation by
:class:`openmm_mpc.run.body_force.BodyForceKick`.

Why a kick and not an ``openmm.Force``: the cosine profile is not the gradient of any potential
(its curl is not zero), and OpenMM's custom forces are all derivatives of an energy; and a force
the plugin's ``MPCStreamingIntegrator`` does not know would make it integrate every particle every
step (VerletIntegrator). Kicks at the collision steps (the default interval) change the velocities
only where the integrator selects its particle sets anyway, so the streaming is kept: a kick costs
one read and one write of the Context's positions and velocities, O(N) in NumPy, per collision.
With an interval of 1 step the kicks approach a continuous force (and the streaming integrator
reselects every step).

In TOML::

    [body_force]
    acceleration_nm_per_ps2 = 0.002
    profile = "cosine"
"""

import numpy as np
from openmm import unit

from openmm_mpc.scene.spec import Part, Unit, choice, integer, quantity

#: nm/ps², OpenMM's unit of acceleration.
ACCELERATION = Unit(unit.nanometer / unit.picosecond**2, "nm/ps^2", "_nm_per_ps2")
PROFILES = ("constant", "cosine")


class BodyForce(Part):
    """A body force per unit mass along y on every particle: ``acceleration`` times 1 or cos(2π x / L_x).

    Applied as a velocity kick Δv_y = a τ f(x) every ``interval`` MD steps (τ = ``interval`` × time
    step). A constant acceleration changes the total momentum by N m a per unit time; a cosine
    drives the shear flow u_y(x) = U cos(2π x / L_x) with U = A ρ L_x² / (4π² η) in a homogeneous
    fluid (:func:`openmm_mpc.transport.campaigns.shear.forced_amplitude`).

    Examples
    --------
    >>> force = BodyForce(0.002, "cosine")
    >>> force.to_dict()
    {'acceleration_nm_per_ps2': 0.002, 'profile': 'cosine'}
    >>> import numpy as np
    >>> force.kick(np.array([[0.0, 0, 0], [5.0, 0, 0]]), np.zeros((2, 3)), (10.0, 5.0, 5.0), 0.3)[:, 1]
    array([ 0.0006, -0.0006])
    """

    acceleration: float = quantity(ACCELERATION, doc="a (constant) or the amplitude A (cosine); nonzero, either sign")
    profile: str = choice(PROFILES, "constant", doc="f(x): 'constant' (1) or 'cosine' (cos(2π x / L_x))")
    interval: int = integer(None, optional=True,
                            doc="MD steps between kicks; None: the scene's collision interval (every MD step "
                                "where there is no MPC)")

    def _check(self):
        if not np.isfinite(self.acceleration) or self.acceleration == 0.0:
            raise ValueError(f"acceleration: must be a finite nonzero acceleration (nm/ps^2), got {self.acceleration!r}")

    def kick_interval(self, scene):
        """MD steps between kicks in ``scene``: :attr:`interval`, else its collision interval (1 without MPC)."""
        if self.interval is not None:
            return self.interval
        return scene.collision.collision_interval if scene.has_mpc else 1

    def profile_at(self, x, length):
        """f(x) for positions ``x`` (nm) in a box ``length`` (nm) long along x: ones, or cos(2π x / length)."""
        x = np.asarray(x, dtype=float)
        return np.ones_like(x) if self.profile == "constant" else np.cos(2.0 * np.pi * x / length)

    def kick(self, positions, velocities, box_lengths, elapsed):
        """The velocities after one kick, v_y + a ``elapsed`` f(x) (``velocities`` is not changed).

        Parameters
        ----------
        positions, velocities : numpy.ndarray
            N×3, nm and nm/ps.
        box_lengths : sequence of float
            (L_x, L_y, L_z), nm.
        elapsed : float
            τ, the time the kick stands for (ps).
        """
        kicked = np.array(velocities, dtype=float)
        kicked[:, 1] += self.acceleration * elapsed * self.profile_at(np.asarray(positions)[:, 0], box_lengths[0])
        return kicked

    def check_scene(self, scene):
        """ValueError naming ``body_force.profile`` where the scene would cancel a constant acceleration.

        A scene with a buffer removes the total momentum (the buffer force's CMMotionRemover, or the
        streaming integrator's removal at every collision), and a uniform acceleration changes
        nothing else: it would silently do nothing. A cosine has no net momentum and is kept.
        """
        if self.profile == "constant" and scene.has_buffer:
            raise ValueError("body_force.profile: a constant acceleration in a scene with a buffer is undone by the "
                             "removal of the total momentum that the buffer force needs; use profile='cosine', or "
                             "a scene without a buffer")
