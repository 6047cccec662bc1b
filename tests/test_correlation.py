"""On-the-fly correlation reporters and the VACF tail formulas, on data with known answers."""

import numpy as np
import pytest

from openmm_mpc.analysis.correlation import TransverseCurrentReporter, VelocityAutocorrelationReporter
from openmm_mpc.transport.estimators import velocity_autocorrelation
from openmm_mpc.transport.tails import (continuum_tail, fit_tail, periodic_box_tail, power_law_fit,
                                       power_law_fit_linear)
from test_transport import ornstein_uhlenbeck


def test_vacf_reporter_equals_stored_trajectory_estimator():
    """The ring buffer sees every origin: it must equal the FFT estimator on the same frames to rounding."""
    rng = np.random.default_rng(3)
    velocities = ornstein_uhlenbeck(1200, (40, 3), 0.1, 0.5, 0.2, rng)
    reporter = VelocityAutocorrelationReporter(1, 30, block_samples=120, n_blocks=10)
    for frame in velocities:
        reporter.add_sample(frame)
    assert np.max(np.abs(reporter.vacf() - velocity_autocorrelation(velocities, 30))) < 1e-14


def test_vacf_reporter_recovers_ou_decay_and_diffusion_within_errors():
    """OU velocities, C(τ) = σ² e^(−τ/τc) and D = σ² τc (trapezoid bias at dt/τc = 0.1 is 0.08%)."""
    rng = np.random.default_rng(4)
    dt, tau, variance = 0.1, 1.0, 0.2
    velocities = ornstein_uhlenbeck(6000, (50, 3), dt, tau, variance, rng)
    reporter = VelocityAutocorrelationReporter(1, 60, block_samples=600, n_blocks=10)
    for frame in velocities:
        reporter.add_sample(frame)
    normalized, error = reporter.normalized()
    lags = np.arange(61) * dt
    assert np.all(np.abs(normalized[1:40] - np.exp(-lags[1:40] / tau)) < 5 * error[1:40])
    estimate = reporter.diffusion(dt)
    exact = variance * tau * (1 - np.exp(-6.0))  # integral to 6 τc
    assert abs(estimate.value - exact) < 5 * estimate.error
    assert estimate.error < 0.05 * exact  # the test can fail: the error bar is meaningful


def test_vacf_reporter_sparse_lags_equal_the_dense_ones():
    """Correlating only chosen lags must give exactly the dense reporter's values at those lags."""
    rng = np.random.default_rng(6)
    velocities = ornstein_uhlenbeck(800, (30, 3), 0.1, 0.5, 0.2, rng)
    dense = VelocityAutocorrelationReporter(1, 40, block_samples=80, n_blocks=10)
    lags = np.array([0, 1, 2, 5, 11, 23, 40])
    sparse = VelocityAutocorrelationReporter(1, 40, block_samples=80, n_blocks=10, lags=lags)
    for frame in velocities:
        dense.add_sample(frame)
        sparse.add_sample(frame)
    assert np.max(np.abs(sparse.block_vacfs() - dense.block_vacfs()[:, lags])) < 1e-15
    assert np.allclose(sparse.lag_times(0.1), lags * 0.1, rtol=1e-12, atol=0)
    # D is the trapezoid over the sparse lags' own times (not a uniform spacing).
    blocks = dense.block_vacfs()[:, lags]
    expected = np.trapezoid(blocks, x=lags * 0.1, axis=1).mean()
    assert abs(sparse.diffusion(0.1).value - expected) < 1e-15


@pytest.mark.parametrize("lags", [[1, 2, 3], [0, 3, 2], [0, 5, 50], [0.0, 1.0]])
def test_vacf_reporter_rejects_bad_lags(lags):
    with pytest.raises(ValueError, match="lags"):
        VelocityAutocorrelationReporter(1, 40, block_samples=80, lags=lags)


def test_vacf_reporter_rejects_blocks_shorter_than_the_lag():
    with pytest.raises(ValueError, match="block_samples"):
        VelocityAutocorrelationReporter(10, 100, block_samples=50)
    with pytest.raises(ValueError, match="n_blocks"):
        VelocityAutocorrelationReporter(10, 10, block_samples=50, n_blocks=1)


def test_transverse_current_viscosity_of_a_synthetic_mode():
    """Complex OU currents with decay rate ν k²: the fit must return ν."""
    rng = np.random.default_rng(5)
    box_x, nu, sample_time = 7.0, 0.13, 0.1
    k = 2 * np.pi / box_x
    tau = 1 / (nu * k**2)
    real = ornstein_uhlenbeck(20000, (1, 2), sample_time, tau, 1.0, rng)
    imaginary = ornstein_uhlenbeck(20000, (1, 2), sample_time, tau, 1.0, rng)
    reporter = TransverseCurrentReporter(np.ones(3), box_x, report_interval=10)
    reporter.currents = list(real + 1j * imaginary)
    estimate = reporter.kinematic_viscosity(0.01, max_lag=300, n_blocks=5)
    assert abs(estimate.value - nu) < 4 * estimate.error
    assert estimate.error < 0.1 * nu


def test_periodic_box_tail_is_continuum_minus_the_k0_mode_at_short_times():
    times = np.array([0.5, 1.0, 2.0])
    box, density = 7.0, 20.35
    n_particles = density * box**3
    continuum = continuum_tail(times, 0.005, 0.13, density)
    lattice = periodic_box_tail(times, 0.005, 0.13, (box, box, box), n_particles)
    # Poisson summation: image terms are exp(−L²/(4(D+ν)t)) ≤ e^(−46) here.
    np.testing.assert_allclose(lattice, continuum - 2 / (3 * n_particles), rtol=1e-9)
    assert periodic_box_tail([1e4], 0.005, 0.13, (box, box, box), n_particles)[0] < 1e-20  # all modes decayed


def test_power_law_fit_recovers_the_exponent():
    times = np.linspace(1, 10, 30)
    exponent, amplitude, error = power_law_fit(times, 2e-3 * times**-1.5)
    assert exponent == pytest.approx(-1.5, abs=1e-12) and amplitude == pytest.approx(2e-3, rel=1e-12)
    with pytest.raises(ValueError, match="not positive"):
        power_law_fit(times, np.sin(times))


def test_linear_power_law_fit_takes_noisy_negative_points_and_covers_the_truth():
    """A t^-1.5 tail with Gaussian noise as large as its end: some points are negative; the fit's
    exponent must be within 3 of its standard errors of −1.5 (and the error must be finite)."""
    rng = np.random.default_rng(6)
    times = np.linspace(5, 12, 70)
    truth = 4e-2 * times**-1.5
    errors = np.full(times.size, 1e-3)
    values = truth + rng.normal(size=times.size) * errors
    assert np.any(values < 0)
    exponent, amplitude, error = power_law_fit_linear(times, values, errors)
    assert np.isfinite(error) and 0 < error < 1.0
    assert abs(exponent + 1.5) < 3 * error


def test_fit_tail_recovers_minus_three_halves_with_an_honest_error():
    """A t^-1.5 tail on the 5–12 ps window of vacf_tails.py (0.1 ps lags, 71 points) with independent
    Gaussian noise of 10% of its value at 12 ps: the fitted exponent of each of 40 noise draws must be
    within 4 of its own standard errors of −1.5 (a 4σ miss has probability 6e-5 per draw), and the pulls
    (p + 1.5)/σ_p must scatter with a standard deviation in [0.7, 1.35] (the 99% range of the sample
    standard deviation of 40 unit normals is about 0.77–1.24; the wider band leaves room for the
    linearised error of a non-linear fit). The error itself must be small enough to mean something."""
    times = np.arange(0.0, 15.05, 0.1)
    truth = 2e-2 * np.where(times > 0, times, 1.0) ** -1.5
    errors = np.full(times.size, 0.1 * 2e-2 * 12.0**-1.5)
    pulls = []
    for seed in range(40):
        values = truth + np.random.default_rng(seed).normal(size=times.size) * errors
        fit = fit_tail(times, values, errors, (5.0, 12.0))
        assert fit.ok and fit.n_points == 71 and fit.reason is None
        assert 0 < fit.exponent_error < 0.1
        assert abs(fit.exponent + 1.5) < 4 * fit.exponent_error
        pulls.append((fit.exponent + 1.5) / fit.exponent_error)
    assert 0.7 < np.std(pulls, ddof=1) < 1.35
    assert "nan" not in fit.label() and fit.label().startswith("p = -1.")


def test_fit_tail_gives_a_reason_where_the_tail_changes_sign():
    """A tail that crosses zero inside the window (2e-3 t^-1.5 − 1.2e-4 is zero at 6.5 ps) has no
    power-law exponent: the fit must say so in words, not return NaN or a number."""
    times = np.arange(0.1, 15.05, 0.1)
    values = 2e-3 * times**-1.5 - 1.2e-4 + np.random.default_rng(1).normal(size=times.size) * 1e-6
    errors = np.full(times.size, 1e-6)
    fit = fit_tail(times, values, errors, (5.0, 12.0))
    assert not fit.ok and fit.exponent is None and fit.exponent_error is None
    assert "changes sign" in fit.reason
    assert fit.label().startswith("no fit (5–12 ps): the tail changes sign") and "nan" not in fit.label()
    # Mostly positive but one point 5 errors below zero: not noise on a positive tail either.
    values = 2e-3 * times**-1.5
    values[times > 11.95] = -5e-6
    fit = fit_tail(times, values, errors, (5.0, 12.0))
    assert not fit.ok and "negative by more than 4 errors at t = 12 ps" in fit.reason
    # Too few points, a NaN, a zero error: reasons too.
    assert "needs at least 3" in fit_tail(times, values, errors, (5.0, 5.15)).reason
    broken = 2e-3 * times**-1.5
    broken[60] = np.nan
    assert "not finite" in fit_tail(times, broken, errors, (5.0, 12.0)).reason
    assert "no positive error" in fit_tail(times, 2e-3 * times**-1.5, np.zeros(times.size), (5.0, 12.0)).reason
    with pytest.raises(ValueError, match="window"):
        fit_tail(times, values, errors, (12.0, 5.0))
