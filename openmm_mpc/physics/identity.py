"""How each particle's identity w is set: by position, constant, or a random walk in [0, 1]."""

import numpy as np

from openmm_mpc.physics.philox import DOMAIN_IDENTITY_WALK, box_muller, uniforms
from openmm_mpc.scene.spec import Part, integer, number, tagged_from_dict


class PositionIdentity(Part):
    """w = w(position) from the scene's geometry (the coupled LJ–MPC box).

    Each identity answers what the model needs to know about it, given the scene's placed
    ``geometry`` and box edge lengths ``box_lengths`` (3 values, nm): whether any particle can feel LJ forces
    (``has_lj``), whether any cell can collide (``has_mpc``), whether w ever changes
    (``weights_fixed``), whether there is a buffer (``has_buffer``), the initial w, and how w is
    renewed between steps (``weight_update_interval``, ``next_weights``).

    Examples
    --------
    >>> from openmm_mpc import PositionIdentity, SlabGeometry
    >>> identity = PositionIdentity()
    >>> identity.has_buffer(SlabGeometry(2.1, 1.4).placed((11.2, 3.5, 3.5)))
    True
    """

    mode = "position"
    tag = ("mode", mode)
    #: w follows from the geometry (a force can evaluate it from positions), not per-particle values.
    per_particle = False

    def has_lj(self, geometry, box_lengths):
        return not geometry.is_empty

    def has_mpc(self, geometry, box_lengths):
        return not geometry.fills_box(box_lengths)

    def weights_fixed(self, geometry, box_lengths):
        return geometry.is_empty or geometry.fills_box(box_lengths)

    def has_buffer(self, geometry):
        return geometry.buffer_width > 0

    def initial_weights(self, positions, geometry, box_lengths, seed):
        """w of each particle at ``positions`` (N×3, nm)."""
        return geometry.switching_weight(positions, box_lengths)

    def weight_update_interval(self, run):
        """MD steps between refreshes of per-particle w, for forces that hold w per particle."""
        return run.weight_refresh_interval

    def next_weights(self, weights, positions, geometry, box_lengths, seed, update_index):
        return geometry.switching_weight(positions, box_lengths)



class ConstantIdentity(Part):
    """Every particle has the same fixed identity ``weight`` ∈ [0, 1] (the seed's hydrodynamics check).

    Examples
    --------
    >>> ConstantIdentity(0.5).has_lj(None, 11.2), ConstantIdentity(0.5).has_mpc(None, 11.2)
    (True, True)
    """

    mode = "constant"
    tag = ("mode", mode)
    per_particle = True

    weight: float = number(low=0.0, high=1.0, doc="The switching weight of every particle, dimensionless")

    def has_lj(self, geometry, box_lengths):
        return self.weight > 0

    def has_mpc(self, geometry, box_lengths):
        return self.weight < 1

    def weights_fixed(self, geometry, box_lengths):
        return True

    def has_buffer(self, geometry):
        return False

    def weight_update_interval(self, run):
        return None

    def initial_weights(self, positions, geometry, box_lengths, seed):
        return np.full(len(positions), self.weight)


class RandomWalkIdentity(Part):
    """Each particle's w performs a Gaussian random walk in [0, 1] with reflecting ends.

    Every ``update_interval`` MD steps, w ← reflect(w + step_size · ξ), ξ a standard normal
    drawn from the counter (particle, update index) so a restart continues exactly.

    A jump of w does work on the interpolated pairs, so the walk heats the fluid: the seed's walk
    (0.1 every 10 steps) at about 90 K/ps between thermostat events. Use it with the cell
    thermostat on every cell with 0 < w_cm < 1 at every MD step, which conserves each cell's
    momentum: ``MBSThermostat(T, buffer_cells=True, passes_between_collisions=n - 1)`` for a
    collision interval of n steps. In the default fluid that keeps the mean T 0.3% above T, against
    +3.5% with the default scene's two passes and +14% with none (docs/validation.md §7b,
    ``validation/random_walk_heating.py``). The every-step rescaling adds momentum transport (the
    random-walk fluid's ν is then 0.195 nm²/ps by periodic forcing), so compare its tail or flow with
    its own measured D and ν.

    Examples
    --------
    >>> RandomWalkIdentity(0.05, update_interval=10).weight_update_interval(None)
    10
    """

    mode = "random_walk"
    tag = ("mode", mode)
    per_particle = True

    step_size: float = number(low=0.0, high=1.0, low_open=True, doc="Standard deviation of one update of w")
    update_interval: int = integer(1, doc="MD steps between updates")
    initial_weight: float = number(None, low=0.0, high=1.0, optional=True,
                                   doc="Starting w of every particle; None draws w uniformly in [0, 1]")

    def has_lj(self, geometry, box_lengths):
        return True

    def has_mpc(self, geometry, box_lengths):
        return True

    def weights_fixed(self, geometry, box_lengths):
        return False

    def has_buffer(self, geometry):
        return False

    def weight_update_interval(self, run):
        return self.update_interval

    def next_weights(self, weights, positions, geometry, box_lengths, seed, update_index):
        return self.advance(weights, seed, update_index)

    def initial_weights(self, positions, geometry, box_lengths, seed):
        if self.initial_weight is not None:
            return np.full(len(positions), self.initial_weight)
        return np.random.default_rng([seed, DOMAIN_IDENTITY_WALK]).uniform(0.0, 1.0, len(positions))

    def advance(self, weights, seed, update_index):
        """Weights after update number ``update_index`` (pure function of its arguments)."""
        u = uniforms(seed, np.arange(weights.size, dtype=np.uint64), update_index, 0, DOMAIN_IDENTITY_WALK)
        walked = weights + self.step_size * box_muller(u[0], u[1])
        # Reflect into [0, 1]: fold with period 2, then mirror the upper half.
        folded = np.mod(walked, 2.0)
        return np.where(folded > 1.0, 2.0 - folded, folded)


IDENTITIES = (PositionIdentity, ConstantIdentity, RandomWalkIdentity)


def identity_from_dict(data):
    """The identity of a scene's ``[identity]`` table (its ``mode`` picks the class; default position)."""
    return tagged_from_dict(IDENTITIES, data, "identity", "position")
