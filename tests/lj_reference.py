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


def solute_solvent_pair_sum(positions, weights, solute, sigma, epsilon, box, lj):
    """Forces (N, 3), energy of Σ_{i solute, j solvent} w_j [U_ij(r) − U_ij(r_c)] with Lorentz–Berthelot
    σ_ij = (σ_i + σ)/2, ε_ij = √(ε_i ε) (``sigma``, ``epsilon``: the solute's, one per index in ``solute``;
    the solvent's from ``lj``), the cap at (cap_distance/σ) σ_ij, and Σ |f_ij| per particle."""
    solvent = np.setdiff1d(np.arange(len(positions)), solute)
    delta = positions[solute][:, None, :] - positions[solvent][None, :, :]
    delta -= box * np.round(delta / box)
    r = np.linalg.norm(delta, axis=2)
    sig = 0.5 * (np.asarray(sigma)[:, None] + lj.sigma)
    eps = np.sqrt(np.asarray(epsilon)[:, None] * lj.epsilon)
    cap = lj.cap_distance / lj.sigma * sig
    held = np.maximum(r, cap)
    s6 = (sig / held) ** 6
    u_lj = 4 * eps * (s6 * s6 - s6)
    f_lj = 24 * eps * (2 * s6 * s6 - s6) / held
    u = np.where(r < cap, u_lj + f_lj * (cap - r), u_lj)
    sc6 = (sig / lj.cutoff) ** 6
    inside = r < lj.cutoff
    w = weights[solvent][None, :]
    energy = np.sum(np.where(inside, w * (u - 4 * eps * (sc6 * sc6 - sc6)), 0.0))
    magnitude = np.where(inside, w * f_lj / r, 0.0)
    pair = magnitude[:, :, None] * delta
    forces = np.zeros_like(positions)
    forces[solute] = pair.sum(axis=1)
    forces[solvent] = -pair.sum(axis=0)
    scale = np.zeros(len(positions))
    scale[solute] = np.sum(np.abs(magnitude) * r, axis=1)
    scale[solvent] = np.sum(np.abs(magnitude) * r, axis=0)
    return forces, energy, scale
