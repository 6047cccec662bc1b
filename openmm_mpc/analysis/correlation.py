"""Reporters that accumulate time correlations while a Simulation runs, without storing trajectories.

- :class:`VelocityAutocorrelationReporter`: the VACF C(τ) = ⟨v_x(t) v_x(t + τ)⟩ (averaged over
  the three components and the selected particles), every report an origin, with block errors.
- :class:`TransverseCurrentReporter`: the transverse momentum current j(k, t) at the box's
  smallest wave vectors along x, from which ν follows (``kinematic_viscosity``).

Both are ordinary ``openmm.app.Simulation`` reporters; append them after the model's driver.
"""

import numpy as np
from openmm import unit

from openmm_mpc._units import require_int
from openmm_mpc.analysis.reporters import PeriodicReporter
from openmm_mpc.transport.estimators import Estimate, autocorrelation_complex


class VelocityAutocorrelationReporter(PeriodicReporter):
    """Accumulates the velocity autocorrelation function on the fly.

    A ring buffer holds the last ``max_lag + 1`` velocity frames; each new frame is correlated
    with all of them, so every report is a time origin and memory is (max_lag + 1) · N · 3 floats.

    Parameters
    ----------
    report_interval : int
        MD steps between velocity samples (the lag spacing is report_interval · Δt).
    max_lag : int
        Largest lag, in samples (>= 1).
    block_samples : int
        Time origins per block of the error analysis; must exceed ``max_lag``.
    n_blocks : int
        Number of consecutive blocks (>= 2); samples after the last block are not used. Default 10.
    particle_indices : array-like of int or None
        Particles whose VACF is taken; None (default) all.
    start_step : int
        Samples before this step are skipped (equilibration). Default 0.
    lags : array-like of int or None
        Only these lags (in samples, strictly increasing, starting at 0, none above ``max_lag``) are
        correlated; None (default) every lag 0 … max_lag. Sparse (e.g. logarithmic) lags cut the
        cost of a long tail in a large box, (number of lags) · N · 3 per sample, while memory
        stays (max_lag + 1) · N · 3.

    Notes
    -----
    Velocities are those the integrator holds (leapfrog: half-step). Lags are attributed to the
    block of the later frame; a block's lags near its start use origins from the previous block,
    which is harmless when a block is much longer than ``max_lag``.
    """

    def __init__(self, report_interval, max_lag, block_samples, n_blocks=10, particle_indices=None, start_step=0,
                 lags=None):
        self.report_interval = require_int(report_interval, "report_interval", what=" number of MD steps")
        self.max_lag = require_int(max_lag, "max_lag", what=" number of samples")
        self.block_samples = require_int(block_samples, "block_samples", what=" number of samples")
        self.n_blocks = require_int(n_blocks, "n_blocks", minimum=2)
        if self.block_samples <= self.max_lag:
            raise ValueError(f"block_samples: a block must be longer than max_lag ({self.max_lag}) samples, "
                             f"got {self.block_samples}")
        self.start_step = int(start_step)
        self.particle_indices = None if particle_indices is None else np.asarray(particle_indices, dtype=np.int64)
        if lags is None:
            self.lags = np.arange(self.max_lag + 1)
        else:
            self.lags = np.asarray(lags)
            if (self.lags.ndim != 1 or self.lags.size < 2 or not np.issubdtype(self.lags.dtype, np.integer)
                    or self.lags[0] != 0 or np.any(np.diff(self.lags) <= 0) or self.lags[-1] > self.max_lag):
                raise ValueError(f"lags: must be strictly increasing integers from 0 to at most max_lag "
                                 f"({self.max_lag}), got {lags!r}")
            self.lags = self.lags.astype(np.int64)
        self._ring = None
        self.n_samples = 0
        self._sums = np.zeros((self.n_blocks, self.lags.size))
        self._counts = np.zeros((self.n_blocks, self.lags.size))

    include = ("velocities",)

    def report(self, simulation, state):
        if not self.sampling(simulation):
            return
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        if self.particle_indices is not None:
            velocities = velocities[self.particle_indices]
        self.add_sample(np.asarray(velocities, dtype=float))

    def add_sample(self, velocities):
        """Add one frame of velocities (N, 3), nm/ps (what ``report`` does; usable on stored frames)."""
        if self._ring is None:
            self._ring = np.zeros((self.max_lag + 1,) + velocities.shape)
        block = self.n_samples // self.block_samples
        slot = self.n_samples % (self.max_lag + 1)
        self._ring[slot] = velocities
        if block < self.n_blocks:
            available = int(np.searchsorted(self.lags, self.n_samples, side="right"))
            # Lag ℓ pairs this frame with the one stored ℓ samples ago, at slot (slot − ℓ) mod (L + 1).
            slots = (slot - self.lags[:available]) % (self.max_lag + 1)
            if 2 * self.lags.size > self.max_lag + 1:
                # Most frames are needed: one matrix-vector product over the whole ring, a single
                # BLAS call (a call per lag cost 1.6-5.6x as much for 251 lags of 54,000 particles,
                # most of it in BLAS thread hand-offs).
                products = (self._ring.reshape(self._ring.shape[0], -1) @ velocities.ravel())[slots]
            else:
                # One dot product per lag on the stored frame itself: gathering the frames first
                # would copy (number of lags) · N · 3 floats per sample.
                products = np.array([np.vdot(self._ring[stored], velocities) for stored in slots])
            self._sums[block, :available] += products / (3 * velocities.shape[0])
            self._counts[block, :available] += 1
        self.n_samples += 1

    @property
    def complete_blocks(self):
        return min(self.n_samples // self.block_samples, self.n_blocks)

    def lag_times(self, time_step):
        """Lags in ps for an MD ``time_step`` in ps (one per entry of ``lags``)."""
        return self.lags * self.report_interval * time_step

    def vacf(self):
        """C(τ) per Cartesian component, (nm/ps)², averaged over all blocks filled so far."""
        counts = self._counts.sum(0)
        if counts[0] == 0:
            raise RuntimeError("VelocityAutocorrelationReporter: no samples yet")
        with np.errstate(invalid="ignore"):
            return self._sums.sum(0) / counts

    def block_vacfs(self):
        """C(τ) of each complete block, shape (complete_blocks, number of lags)."""
        n = self.complete_blocks
        if n < 2:
            raise RuntimeError(f"VelocityAutocorrelationReporter: need 2 complete blocks for errors, have {n} "
                               f"({self.n_samples} samples, {self.block_samples} per block)")
        return self._sums[:n] / self._counts[:n]

    def normalized(self):
        """(C(τ)/C(0), standard error over complete blocks), one entry per lag."""
        blocks = self.block_vacfs()
        normalized = blocks / blocks[:, :1]
        return normalized.mean(0), normalized.std(0, ddof=1) / np.sqrt(blocks.shape[0])

    def diffusion(self, time_step, max_lag=None):
        """Green–Kubo D = ∫₀^τ C dt (trapezoid over the lags up to ``max_lag`` samples, default all),
        nm²/ps, block error."""
        end = self.max_lag if max_lag is None else int(max_lag)
        keep = self.lags <= end
        values = np.trapezoid(self.block_vacfs()[:, keep], x=self.lag_times(time_step)[keep], axis=1)
        return Estimate(float(values.mean()), float(values.std(ddof=1) / np.sqrt(values.size)), tuple(values.tolist()))


class TransverseCurrentReporter(PeriodicReporter):
    """Records the transverse momentum currents j_y, j_z at k = 2π·mode/L_x, one complex pair per sample.

    Parameters
    ----------
    masses : numpy.ndarray
        Particle masses, amu.
    box_length_x : float
        L_x, nm.
    report_interval : int
        MD steps between samples.
    modes : sequence of int
        Wave numbers along x (k = 2π mode / L_x). Default (1,).
    start_step : int
        Samples before this step are skipped. Default 0.
    """

    def __init__(self, masses, box_length_x, report_interval, modes=(1,), start_step=0):
        self.masses = np.asarray(masses, dtype=float)
        self.box_length_x = float(box_length_x)
        self.report_interval = require_int(report_interval, "report_interval", what=" number of MD steps")
        self.modes = tuple(require_int(mode, "modes") for mode in modes)
        self.start_step = int(start_step)
        self.currents = []

    def report(self, simulation, state):
        if not self.sampling(simulation):
            return
        x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)[:, 0]
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        k = 2 * np.pi * np.array(self.modes) / self.box_length_x
        phase = np.exp(1j * np.outer(k, x))  # (modes, N)
        momentum = self.masses[:, None] * velocities[:, 1:3]  # transverse components y, z
        self.currents.append(phase @ momentum)  # (modes, 2)

    def correlation(self, max_lag, mode_index=0):
        """Normalised ⟨j(0) j*(τ)⟩ / ⟨|j|²⟩ for τ = 0..max_lag samples, averaged over y and z."""
        series = np.array(self.currents)[:, mode_index, :]
        correlation = np.real(autocorrelation_complex(series, max_lag))
        return correlation / correlation[0]

    def kinematic_viscosity(self, time_step, max_lag, mode_index=0, n_blocks=5, floor=0.2):
        """ν from C_j(τ) = exp(−ν k² τ), fitted through the origin while C_j > ``floor``, nm²/ps, block error.

        Parameters
        ----------
        time_step : float
            MD time step, ps.
        max_lag : int
            Longest lag considered, samples.
        """
        series = np.array(self.currents)[:, mode_index, :]
        k = 2 * np.pi * self.modes[mode_index] / self.box_length_x
        sample_time = self.report_interval * time_step
        length = series.shape[0] // n_blocks
        if length <= max_lag:
            raise ValueError(f"max_lag: {max_lag} samples does not fit in a block of {length} samples")
        values = []
        for block in range(n_blocks):
            correlation = np.real(autocorrelation_complex(series[block * length:(block + 1) * length], max_lag))
            correlation /= correlation[0]
            below = np.nonzero(correlation < floor)[0]
            end = below[0] if below.size else max_lag + 1
            lags = np.arange(1, max(end, 3))
            decay = -np.log(np.maximum(correlation[lags], 1e-12))
            values.append(np.sum(decay * lags) / np.sum(lags**2) / (k**2 * sample_time))
        values = np.array(values)
        return Estimate(float(values.mean()), float(values.std(ddof=1) / np.sqrt(n_blocks)), tuple(values.tolist()))
