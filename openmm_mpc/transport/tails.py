"""The hydrodynamic long-time tail of the velocity autocorrelation function (docs/theory.md §7.1).

Continuum (Ernst, Hauge, van Leeuwen), per Cartesian component and normalised by ⟨v_x²⟩:

    C(t)/C(0) = (2 / (3 n)) [4π (D + ν) t]^(−3/2),

n the number density. In a periodic box the transverse momentum modes are the discrete wave
vectors k = 2π (i, j, l)/L without k = 0 (the total momentum is fixed), which gives

    C(t)/C(0) = (2 / (3 N)) Σ_{k ≠ 0} exp(−(D + ν) k² t),

equal to the continuum form for (D + ν) t ≪ L² apart from the missing k = 0 term, −2/(3N).
"""

import numpy as np


def continuum_tail(times, diffusion, kinematic_viscosity, number_density):
    """Normalised continuum tail (2/(3n)) [4π(D + ν)t]^(−3/2); times in ps, D and ν in nm²/ps, n in nm⁻³."""
    times = np.asarray(times, dtype=float)
    return 2.0 / (3.0 * number_density) * (4 * np.pi * (diffusion + kinematic_viscosity) * times) ** -1.5


def periodic_box_tail(times, diffusion, kinematic_viscosity, box_lengths, n_particles, tolerance=1e-10):
    """Normalised transverse-mode tail of a rectangular periodic box, (2/(3N)) Σ_{k≠0} e^{−(D+ν)k²t}.

    The sum factorises into three one-dimensional theta sums, each taken over |m| up to where
    its terms fall below ``tolerance`` at the earliest time.
    """
    times = np.atleast_1d(np.asarray(times, dtype=float))
    if np.any(times <= 0):
        raise ValueError("times: the lattice sum needs t > 0")
    rate = diffusion + kinematic_viscosity
    product = np.ones_like(times)
    for length in box_lengths:
        k_unit = 2 * np.pi / length
        m_max = int(np.ceil(np.sqrt(-np.log(tolerance) / (rate * k_unit**2 * times.min())))) + 1
        m = np.arange(-m_max, m_max + 1)
        product = product * np.exp(-rate * (k_unit * m[None, :]) ** 2 * times[:, None]).sum(1)
    return 2.0 / (3.0 * n_particles) * (product - 1.0)


def power_law_fit_linear(times, values, errors):
    """Fit values = A t^p by weighted least squares on the values themselves (noise may make some
    negative, which a log–log fit cannot take); returns (p, A, standard error of p).

    The start is the log–log fit of the positive points; ``errors`` are the values' standard errors.
    """
    from scipy.optimize import curve_fit

    times, values, errors = (np.asarray(a, dtype=float) for a in (times, values, errors))
    positive = values > 0
    start = (np.polyfit(np.log(times[positive]), np.log(values[positive]), 1) if positive.sum() >= 2
             else np.array([-1.5, np.log(abs(values).mean())]))
    (amplitude, exponent), covariance = curve_fit(lambda t, a, p: a * t**p, times, values,
                                                  p0=(np.exp(start[1]), start[0]), sigma=errors,
                                                  absolute_sigma=True, maxfev=10000)
    return float(exponent), float(amplitude), float(np.sqrt(covariance[1, 1]))


def power_law_fit(times, values, errors=None):
    """Fit values = A t^p by weighted least squares in log–log; returns (p, A, standard error of p).

    Points with values <= 0 are rejected with ValueError (a log–log fit needs a positive tail).
    Errors, when given, are those of ``values`` and become σ_log = error / value.
    """
    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    if np.any(values <= 0):
        raise ValueError("values: the tail is not positive everywhere in the fit window; shorten the window")
    log_t, log_v = np.log(times), np.log(values)
    sigma = None if errors is None else np.asarray(errors, dtype=float) / values
    coefficients, covariance = np.polyfit(log_t, log_v, 1, w=None if sigma is None else 1 / sigma, cov="unscaled"
                                          if sigma is not None else True)
    return float(coefficients[0]), float(np.exp(coefficients[1])), float(np.sqrt(covariance[0, 0]))
