"""Switching functions: the weight w of a particle from its depth into the hybrid layer."""

import numpy as np


class CosSquaredSwitching:
    """w = cos²(π ξ / 2) for a depth ξ ∈ [0, 1] into the hybrid layer (ESPResSo++'s AdResS form).

    ξ = 0 at the atomistic edge (w = 1) and ξ = 1 at the mesoscopic edge (w = 0); the
    function and its first derivative are continuous at both ends.
    """

    name = "cos2"

    def weight(self, depth):
        """Switching weight for a normalised depth ``depth`` (array-like, clipped to [0, 1])."""
        depth = np.clip(depth, 0.0, 1.0)
        # cos²(π/2) is 3.7e-33 in floating point, not 0: the MPC side must be exactly w = 0.
        return np.where(depth >= 1.0, 0.0, np.cos(0.5 * np.pi * depth) ** 2)

    def __eq__(self, other):
        return type(self) is type(other)

    def __hash__(self):
        return hash(type(self))

    def __repr__(self):
        return "CosSquaredSwitching()"


SWITCHING_FUNCTIONS = {CosSquaredSwitching.name: CosSquaredSwitching}


def switching_from_name(name):
    """The switching function registered under ``name`` (for TOML scenes)."""
    try:
        return SWITCHING_FUNCTIONS[name]()
    except KeyError:
        raise ValueError(f"switching: unknown switching function {name!r}; allowed: {sorted(SWITCHING_FUNCTIONS)}") from None
