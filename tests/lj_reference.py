"""Brute-force NumPy pair sum of the weighted, capped, shifted LJ force (test reference)."""

import numpy as np


def weighted_lj_pair_sum(positions, weights, box, lj):
    """Forces (N, 3) kJ/(mol nm), energy kJ/mol of Σ_{i<j} w_i w_j [U(r) − U(r_c)] at minimum image, and
    Σ_j |f_ij| per particle (the scale of the rounding error of a sum of pair forces)."""
    delta = positions[:, None, :] - positions[None, :, :]
    delta -= box * np.round(delta / box)
    r = np.linalg.norm(delta, axis=2)
    np.fill_diagonal(r, np.inf)
    inside = r < lj.cutoff
    capped = np.maximum(r, lj.cap_distance)
    s6 = (lj.sigma / capped) ** 6
    u_lj = 4 * lj.epsilon * (s6 * s6 - s6)
    f_lj = 24 * lj.epsilon * (2 * s6 * s6 - s6) / capped  # −dU/dr, constant below the cap
    with np.errstate(invalid="ignore"):  # the diagonal (r = inf) is masked out below
        u = np.where(r < lj.cap_distance, u_lj + f_lj * (lj.cap_distance - r), u_lj)
    sc6 = (lj.sigma / lj.cutoff) ** 6
    shift = 4 * lj.epsilon * (sc6 * sc6 - sc6)
    pair_weight = weights[:, None] * weights[None, :] * inside
    energy = 0.5 * np.sum(np.where(inside, pair_weight * (u - shift), 0.0))
    with np.errstate(invalid="ignore"):
        magnitude = np.where(inside, pair_weight * f_lj / r, 0.0)
    forces = np.sum(magnitude[:, :, None] * delta, axis=1)
    return forces, energy, np.sum(np.abs(magnitude) * np.where(inside, r, 0.0), axis=1)
