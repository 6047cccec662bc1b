"""Counter-based random numbers: Philox4x32-10 (Salmon et al., SC'11), vectorised in NumPy.

NumPy ships Philox only as a sequential bit generator; MPC needs random numbers that are a pure
function of (seed, collision index, cell), evaluated for many cells at once and reproducible
bit for bit by the C++ backend. So the 10-round bijection is written out here (a few lines,
checked against the Random123 known-answer vectors in the tests).

Counter layout used throughout the package (all words uint32):

    counter = (index, step, purpose, domain),   key = (seed & 0xffffffff, seed >> 32)

``index`` is a cell or a particle, ``step`` the collision or update index, ``purpose`` selects
independent draws for the same index, ``domain`` one of the ``DOMAIN_*`` constants.
"""

import numbers

import numpy as np

_M0 = np.uint64(0xD2511F53)
_M1 = np.uint64(0xCD9E8D57)
_W0 = 0x9E3779B9
_W1 = 0xBB67AE85
_MASK32 = np.uint64(0xFFFFFFFF)
_SHIFT32 = np.uint64(32)

#: Domains keep the streams of different random processes apart.
DOMAIN_COLLISION = 1
DOMAIN_GRID_SHIFT = 2
DOMAIN_IDENTITY_WALK = 3
DOMAIN_THERMOSTAT_PASS = 4  # thermostat passes between collisions (grid shift and Gamma draws)
#: ``index`` value reserved for draws that belong to a whole collision rather than to a cell.
GLOBAL_INDEX = 0xFFFFFFFF

_TWO_POW_MINUS_32 = 2.0**-32


def philox4x32_10(counter, key):
    """Apply Philox4x32-10 to a batch of counters.

    Parameters
    ----------
    counter : sequence of four array-likes (or scalars) of uint32
        The four counter words; they broadcast against each other.
    key : pair of int
        The two key words.

    Returns
    -------
    tuple of four numpy.ndarray of dtype uint64 holding 32-bit values
    """
    c0, c1, c2, c3 = (np.asarray(word, dtype=np.uint64) & _MASK32 for word in counter)
    c0, c1, c2, c3 = np.broadcast_arrays(c0, c1, c2, c3)
    k0, k1 = int(key[0]) & 0xFFFFFFFF, int(key[1]) & 0xFFFFFFFF
    for round_index in range(10):
        if round_index:
            k0 = (k0 + _W0) & 0xFFFFFFFF
            k1 = (k1 + _W1) & 0xFFFFFFFF
        product0 = _M0 * c0
        product1 = _M1 * c2
        c0, c1, c2, c3 = (
            (product1 >> _SHIFT32) ^ c1 ^ np.uint64(k0),
            product1 & _MASK32,
            (product0 >> _SHIFT32) ^ c3 ^ np.uint64(k1),
            product0 & _MASK32,
        )
    return c0, c1, c2, c3


def require_seed(seed, name="seed"):
    """``seed`` as an int if it is an integer in [0, 2**64) (Philox's key), else ValueError naming ``name``."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= seed < 2**64:
        raise ValueError(f"{name}: must be an integer in [0, 2**64), got {seed!r}")
    return int(seed)


def seed_key(seed):
    """Split a non-negative 64-bit seed into Philox's two key words."""
    seed = require_seed(seed)
    return seed & 0xFFFFFFFF, seed >> 32


def uniforms(seed, index, step, purpose, domain):
    """Four independent uniforms in the open interval (0, 1) per counter.

    Each uniform is (u32 + 0.5) / 2**32, exact in double precision, so the C++ backend
    reproduces it bit for bit.

    Returns
    -------
    numpy.ndarray of shape (4,) + broadcast shape of the counter words
    """
    words = philox4x32_10((index, step, purpose, domain), seed_key(seed))
    return (np.stack(words).astype(np.float64) + 0.5) * _TWO_POW_MINUS_32


def box_muller(u_radius, u_angle):
    """Standard normal variate from two uniforms in (0, 1) (cosine branch of Box–Muller)."""
    return np.sqrt(-2.0 * np.log(u_radius)) * np.cos(2.0 * np.pi * u_angle)


def gamma_variates(seed, index, step, domain, shape, first_purpose=1, max_rounds=64):
    """Gamma(shape, 1) variates, one per counter index, by Marsaglia–Tsang rejection.

    Round r draws from counter (index, step, first_purpose + r, domain): a normal from two
    uniforms and an acceptance uniform. Only the indices still rejected go to the next round,
    so the work is a loop over rounds, not over indices, and each index's result depends
    only on its own counters.

    Parameters
    ----------
    index : numpy.ndarray of int
        Counter indices (cells).
    shape : numpy.ndarray of float
        Gamma shape parameters, each >= 1.
    """
    index = np.asarray(index)
    shape = np.asarray(shape, dtype=float)
    if np.any(shape < 1.0):
        raise ValueError("shape: Marsaglia–Tsang without boosting needs shape >= 1")
    d = shape - 1.0 / 3.0
    c = 1.0 / np.sqrt(9.0 * d)
    result = np.empty_like(d)
    pending = np.arange(index.size)
    for round_index in range(max_rounds):
        if pending.size == 0:
            return result
        u = uniforms(seed, index[pending], step, first_purpose + round_index, domain)
        normal = box_muller(u[0], u[1])
        v = (1.0 + c[pending] * normal) ** 3
        positive = v > 0.0
        safe_v = np.where(positive, v, 1.0)
        dp = d[pending]
        accept = positive & (np.log(u[2]) < 0.5 * normal**2 + dp - dp * safe_v + dp * np.log(safe_v))
        result[pending[accept]] = dp[accept] * safe_v[accept]
        pending = pending[~accept]
    if pending.size:
        raise RuntimeError(f"gamma_variates: {pending.size} draws not accepted after {max_rounds} rounds")
    return result
