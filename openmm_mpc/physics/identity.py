"""How each particle's identity w is set: by position, constant, or a random walk in [0, 1]."""

import numbers

import numpy as np

from openmm_mpc._units import require_int
from openmm_mpc.physics.philox import DOMAIN_IDENTITY_WALK, box_muller, uniforms


class PositionIdentity:
    """w = w(x) from the scene's geometry (the coupled LJ–MPC box).

    Each identity answers what the model needs to know about it, given the scene's placed
    ``geometry`` and box length ``box_x`` (nm): whether any particle can feel LJ forces
    (``has_lj``), whether any cell can collide (``has_mpc``), whether w ever changes
    (``weights_fixed``), whether there is a buffer (``has_buffer``), the initial w, and how w is
    renewed between steps (``weight_update_interval``, ``next_weights``).

    Example
    -------
    >>> from openmm_mpc import PositionIdentity, SlabGeometry
    >>> identity = PositionIdentity()
    >>> identity.has_buffer(SlabGeometry(2.1, 1.4).placed(11.2))
    True
    """

    mode = "position"
    #: w follows from the geometry (a force can evaluate it from positions), not per-particle values.
    per_particle = False

    def has_lj(self, geometry, box_x):
        return geometry.total_width > 0

    def has_mpc(self, geometry, box_x):
        return geometry.atomistic_width < box_x

    def weights_fixed(self, geometry, box_x):
        return geometry.total_width == 0 or geometry.atomistic_width >= box_x

    def has_buffer(self, geometry):
        return geometry.buffer_width > 0

    def initial_weights(self, positions, geometry, box_x, seed):
        """w(x) of each particle at ``positions`` (N×3, nm)."""
        return geometry.switching_weight(positions[:, 0], box_x)

    def weight_update_interval(self, run):
        """MD steps between refreshes of per-particle w, for forces that hold w per particle."""
        return run.weight_refresh_interval

    def next_weights(self, weights, positions, geometry, box_x, seed, update_index):
        return geometry.switching_weight(positions[:, 0], box_x)

    def to_dict(self):
        return {"mode": self.mode}

    def __eq__(self, other):
        return type(self) is type(other)

    def __repr__(self):
        return "PositionIdentity()"


class ConstantIdentity:
    """Every particle has the same fixed identity ``weight`` ∈ [0, 1] (the seed's hydrodynamics check).

    Parameters
    ----------
    weight : float
        The switching weight of every particle, dimensionless, in [0, 1].
    """

    mode = "constant"
    per_particle = True

    def has_lj(self, geometry, box_x):
        return self.weight > 0

    def has_mpc(self, geometry, box_x):
        return self.weight < 1

    def weights_fixed(self, geometry, box_x):
        return True

    def has_buffer(self, geometry):
        return False

    def weight_update_interval(self, run):
        return None

    def __init__(self, weight):
        if isinstance(weight, bool) or not isinstance(weight, numbers.Real):
            raise TypeError(f"weight: expected a number in [0, 1], got {type(weight).__name__}")
        if not 0.0 <= weight <= 1.0:
            raise ValueError(f"weight: constant identity must be in [0, 1], got {weight}")
        self.weight = float(weight)

    def initial_weights(self, positions, geometry, box_x, seed):
        return np.full(len(positions), self.weight)

    def to_dict(self):
        return {"mode": self.mode, "weight": self.weight}

    def __eq__(self, other):
        return isinstance(other, ConstantIdentity) and other.weight == self.weight

    def __repr__(self):
        return f"ConstantIdentity(weight={self.weight})"


class RandomWalkIdentity:
    """Each particle's w performs a Gaussian random walk in [0, 1] with reflecting ends.

    Every ``update_interval`` MD steps, w ← reflect(w + step_size · ξ), ξ a standard normal
    drawn from the counter (particle, update index) so a restart continues exactly.

    Parameters
    ----------
    step_size : float
        Standard deviation of one update of w, dimensionless, in (0, 1].
    update_interval : int
        MD steps between updates, >= 1. Default 1.
    initial_weight : float or None
        Starting w of every particle in [0, 1]; None (default) draws w uniformly in [0, 1].
    """

    mode = "random_walk"
    per_particle = True

    def has_lj(self, geometry, box_x):
        return True

    def has_mpc(self, geometry, box_x):
        return True

    def weights_fixed(self, geometry, box_x):
        return False

    def has_buffer(self, geometry):
        return False

    def weight_update_interval(self, run):
        return self.update_interval

    def next_weights(self, weights, positions, geometry, box_x, seed, update_index):
        return self.advance(weights, seed, update_index)

    def __init__(self, step_size, update_interval=1, initial_weight=None):
        if isinstance(step_size, bool) or not isinstance(step_size, numbers.Real):
            raise TypeError(f"step_size: expected a number in (0, 1], got {type(step_size).__name__}")
        if not 0.0 < step_size <= 1.0:
            raise ValueError(f"step_size: random-walk step must be in (0, 1], got {step_size}")
        update_interval = require_int(update_interval, "update_interval", what=" number of MD steps")
        if initial_weight is not None:
            if isinstance(initial_weight, bool) or not isinstance(initial_weight, numbers.Real) or not 0.0 <= initial_weight <= 1.0:
                raise ValueError(f"initial_weight: must be in [0, 1] or None, got {initial_weight!r}")
            initial_weight = float(initial_weight)
        self.step_size = float(step_size)
        self.update_interval = int(update_interval)
        self.initial_weight = initial_weight

    def initial_weights(self, positions, geometry, box_x, seed):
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

    def to_dict(self):
        data = {"mode": self.mode, "step_size": self.step_size, "update_interval": self.update_interval}
        if self.initial_weight is not None:
            data["initial_weight"] = self.initial_weight
        return data

    def __eq__(self, other):
        return isinstance(other, RandomWalkIdentity) and other.to_dict() == self.to_dict()

    def __repr__(self):
        return (f"RandomWalkIdentity(step_size={self.step_size}, update_interval={self.update_interval}, "
                f"initial_weight={self.initial_weight})")


IDENTITY_MODES = {cls.mode: cls for cls in (PositionIdentity, ConstantIdentity, RandomWalkIdentity)}


def identity_from_dict(data):
    data = dict(data)
    mode = data.pop("mode", "position")
    if mode not in IDENTITY_MODES:
        raise ValueError(f"identity.mode: unknown identity mode {mode!r}; allowed: {sorted(IDENTITY_MODES)}")
    try:
        return IDENTITY_MODES[mode](**data)
    except TypeError as error:
        raise ValueError(f"identity: bad keys for mode {mode!r}: {error}") from None
