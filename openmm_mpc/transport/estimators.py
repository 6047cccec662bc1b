"""Estimators of D and η from time series, each with a statistical error from blocks.

All inputs and outputs are in MD units (nm, ps, amu, kJ/mol, K) unless stated.
Block errors: the series is cut into ``n_blocks`` consecutive blocks, the estimate is made in
each, and the error is the standard error of the block mean, std/√n_blocks (blocks much longer
than the correlation time are close to independent).
"""

import dataclasses

import numpy as np

from openmm_mpc._units import BOLTZMANN

#: Yeh–Hummer constant ξ for a cubic periodic box.
YEH_HUMMER_XI = 2.837297


@dataclasses.dataclass(frozen=True)
class Estimate:
    """A value with its standard error and the per-block values it came from."""

    value: float
    error: float
    blocks: tuple

    def __str__(self):
        return f"{self.value:.6g} ± {self.error:.2g}"


def _blocked(series, n_blocks, estimator):
    """Estimator applied to ``n_blocks`` consecutive blocks of ``series`` (first axis is time)."""
    if n_blocks < 2:
        raise ValueError(f"n_blocks: need at least 2 blocks for an error bar, got {n_blocks}")
    length = series.shape[0] // n_blocks
    values = np.array([estimator(series[i * length:(i + 1) * length]) for i in range(n_blocks)])
    return Estimate(float(values.mean()), float(values.std(ddof=1) / np.sqrt(n_blocks)), tuple(values.tolist()))


def autocorrelation(series, max_lag):
    """⟨a(t) a(t + τ)⟩ over all time origins for τ = 0..max_lag, averaged over the trailing axes.

    Parameters
    ----------
    series : numpy.ndarray, shape (n_frames, ...)
    max_lag : int
        Largest lag in frames (< n_frames).
    """
    series = np.asarray(series, dtype=float)
    n = series.shape[0]
    if not 0 < max_lag < n:
        raise ValueError(f"max_lag: must be in [1, {n - 1}] frames, got {max_lag}")
    flat = series.reshape(n, -1)
    size = 1 << int(np.ceil(np.log2(2 * n)))  # zero padding: a linear, not circular, correlation
    spectrum = np.fft.rfft(flat, n=size, axis=0)
    correlation = np.fft.irfft(spectrum * np.conj(spectrum), n=size, axis=0)[:max_lag + 1]
    return correlation.mean(axis=1) / (n - np.arange(max_lag + 1))


def velocity_autocorrelation(velocities, max_lag):
    """C(τ) = ⟨v(t)·v(t + τ)⟩ / 3 per Cartesian component, (nm/ps)², from (n_frames, N, 3) velocities."""
    return autocorrelation(velocities, max_lag)


def green_kubo_diffusion(velocities, frame_time, max_lag, n_blocks=5):
    """D = ∫₀^τmax ⟨v_x(0) v_x(t)⟩ dt (trapezoid), nm²/ps, with a block error.

    Parameters
    ----------
    velocities : numpy.ndarray, shape (n_frames, N, 3)
        nm/ps, frames ``frame_time`` ps apart.
    max_lag : int
        Upper integration limit in frames; must fit in one block.
    """
    def estimate(block):
        return np.trapezoid(velocity_autocorrelation(block, max_lag), dx=frame_time)
    return _blocked(np.asarray(velocities, dtype=float), n_blocks, estimate)


def einstein_diffusion(positions, frame_time, fit_start, fit_end, n_blocks=5, n_lags=20):
    """D from the slope of MSD(τ) = 6 D τ fitted between lags ``fit_start`` and ``fit_end`` (frames),
    at ``n_lags`` evenly spaced lags (default 20).

    Parameters
    ----------
    positions : numpy.ndarray, shape (n_frames, N, 3)
        Unwrapped positions, nm.
    """
    if not 0 < fit_start < fit_end:
        raise ValueError(f"fit_start, fit_end: need 0 < fit_start < fit_end, got {fit_start}, {fit_end}")
    lags = np.unique(np.linspace(fit_start, fit_end, n_lags).astype(int))

    def estimate(block):
        msd = np.array([np.mean(np.sum((block[lag:] - block[:-lag]) ** 2, axis=2)) for lag in lags])
        return np.polyfit(lags * frame_time, msd, 1)[0] / 6.0
    return _blocked(np.asarray(positions, dtype=float), n_blocks, estimate)


def yeh_hummer_correction(temperature, shear_viscosity, box_length):
    """D_∞ − D_PBC = ξ k_B T / (6 π η L) for a cubic box of edge L (Yeh & Hummer 2004), nm²/ps.

    Parameters
    ----------
    temperature : float
        K.
    shear_viscosity : float
        amu/(nm ps).
    box_length : float
        nm. For a non-cubic box there is no single-L formula; callers pass the cube root of the
        volume and say so (an approximation good to a few per cent for moderate aspect ratios).
    """
    return YEH_HUMMER_XI * BOLTZMANN * temperature / (6 * np.pi * shear_viscosity * box_length)


def green_kubo_viscosity(off_diagonal_stress, frame_time, volume, temperature, max_lag, n_blocks=5):
    """η = V / (k_B T) ∫ ⟨σ_αβ(0) σ_αβ(t)⟩ dt averaged over the given components, amu/(nm ps).

    Parameters
    ----------
    off_diagonal_stress : numpy.ndarray, shape (n_frames, n_components)
        σ_xy, σ_xz, σ_yz, ... in kJ/(mol nm³) (= amu/(nm ps²)).
    volume : float
        nm³.
    """
    kT = BOLTZMANN * temperature

    def estimate(block):
        return volume / kT * np.trapezoid(autocorrelation(block, max_lag), dx=frame_time)
    return _blocked(np.asarray(off_diagonal_stress, dtype=float), n_blocks, estimate)


def transverse_current(positions, velocities, masses, box_length, mode=1):
    """j(t) = Σ_i m_i v_iy exp(i k x_i) (and the same for v_z), k = 2π mode / L_x, per frame.

    Returns
    -------
    numpy.ndarray, complex, shape (n_frames, 2): the y and z transverse currents.
    """
    k = 2 * np.pi * mode / box_length
    phase = np.exp(1j * k * positions[:, :, 0])
    return np.stack([np.sum(masses * velocities[:, :, axis] * phase, axis=1) for axis in (1, 2)], axis=1)


def transverse_current_viscosity(positions, velocities, masses, box_lengths, frame_time, max_lag, mode=1, n_blocks=5):
    """Kinematic viscosity ν from the decay of the transverse current autocorrelation, nm²/ps.

    For hydrodynamic k, C(t) = ⟨j(0) j*(t)⟩ = C(0) exp(−ν k² t): ν is fitted as the slope of
    −ln C(t)/C(0) against k² t over lags where C is above 20% of C(0). Works for any fluid, MPC
    included (its collisional stress is not a pair virial).

    Parameters
    ----------
    positions, velocities : numpy.ndarray, shape (n_frames, N, 3)
    masses : numpy.ndarray, shape (N,)
    box_lengths : sequence of 3 float
        nm; the wave vector is along x.
    """
    k = 2 * np.pi * mode / box_lengths[0]
    current = transverse_current(np.asarray(positions), np.asarray(velocities), masses, box_lengths[0], mode)

    def estimate(block):
        correlation = np.real(autocorrelation_complex(block, max_lag))
        usable = np.nonzero(correlation < 0.2 * correlation[0])[0]
        end = usable[0] if usable.size else max_lag + 1
        lags = np.arange(1, max(end, 3))
        decay = -np.log(np.maximum(correlation[lags] / correlation[0], 1e-12))
        return np.sum(decay * lags) / np.sum(lags**2) / (k**2 * frame_time)  # fit through the origin
    return _blocked(current, n_blocks, estimate)


def autocorrelation_complex(series, max_lag):
    """⟨a(t) a*(t + τ)⟩ for a complex series (n_frames, ...), averaged over trailing axes."""
    series = np.asarray(series)
    n = series.shape[0]
    if not 0 < max_lag < n:
        raise ValueError(f"max_lag: must be in [1, {n - 1}] frames, got {max_lag}")
    flat = series.reshape(n, -1)
    size = 1 << int(np.ceil(np.log2(2 * n)))
    spectrum = np.fft.fft(flat, n=size, axis=0)
    correlation = np.fft.ifft(np.conj(spectrum) * spectrum, n=size, axis=0)[:max_lag + 1]
    return correlation.mean(axis=1) / (n - np.arange(max_lag + 1))


def shear_wave_rate(times, amplitudes):
    """Decay rate Γ of an imposed shear wave's amplitude A(t) = A₀ e^(−Γ t), Γ = ν k², by a
    log-linear least-squares fit; returns (Γ in 1/ps, its standard error)."""
    times = np.asarray(times, dtype=float)
    log_amplitude = np.log(np.asarray(amplitudes, dtype=float))
    coefficients, covariance = np.polyfit(times, log_amplitude, 1, cov=True)
    return -coefficients[0], float(np.sqrt(covariance[0, 0]))
