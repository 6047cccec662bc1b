"""The hydrodynamic long-time tail of the velocity autocorrelation function (docs/theory.md §7.1).

Continuum (Ernst, Hauge, van Leeuwen), per Cartesian component and normalised by ⟨v_x²⟩:

    C(t)/C(0) = (2 / (3 n)) [4π (D + ν) t]^(−3/2),

n the number density. In a periodic box the transverse momentum modes are the discrete wave
vectors k = 2π (i, j, l)/L without k = 0 (the total momentum is fixed), which gives

    C(t)/C(0) = (2 / (3 N)) Σ_{k ≠ 0} exp(−(D + ν) k² t),

equal to the continuum form for (D + ν) t ≪ L² apart from the missing k = 0 term, −2/(3N).

The exponent of a measured tail: :func:`fit_tail` (a :class:`TailFit` with the exponent and its
error, or the reason why a window has none; never NaN). The first VACF run fitted in log–log
(:func:`power_law_fit`, which refuses any point <= 0), wrote NaN where it refused, and its figure
said "exponent nan ± nan".
"""

import dataclasses
import warnings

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


#: A point this many standard errors below zero cannot be noise on a positive tail (one chance in
#: 30,000 per point, under 1% over a few hundred points), so it refuses the fit.
SIGNIFICANTLY_NEGATIVE = 4.0


@dataclasses.dataclass(frozen=True)
class TailFit:
    """The power law A t^p fitted to a tail in a window, or the reason why there is none.

    Attributes
    ----------
    window : tuple of float
        (start, end) of the fit window, ps.
    n_points : int
        Points inside the window.
    exponent, exponent_error, amplitude : float or None
        p, its standard error from the fit (points taken as independent), and A; all None when
        :attr:`reason` is set.
    reason : str or None
        Why no power law was fitted (None when one was): too few points, non-finite or non-positive
        errors, a tail that changes sign in the window, or a fit that did not converge.
    """

    window: tuple
    n_points: int
    exponent: float = None
    exponent_error: float = None
    amplitude: float = None
    reason: str = None

    @property
    def ok(self):
        """Whether a power law was fitted."""
        return self.reason is None

    def label(self, error=None):
        """``p = −1.53 ± 0.11 (5–12 ps)``, with ``error`` in place of the fit's (e.g. a block spread) when
        given, or ``no fit (5–12 ps): reason``; never "nan"."""
        window = f"{self.window[0]:g}–{self.window[1]:g} ps"
        if not self.ok:
            return f"no fit ({window}): {self.reason}"
        shown = self.exponent_error if error is None or not np.isfinite(error) else error
        return f"p = {self.exponent:.2f} ± {shown:.2f} ({window})"

    def to_json(self):
        return {"fit_window_ps": list(self.window), "fit_points": self.n_points, "exponent": self.exponent,
                "exponent_error_fit": self.exponent_error, "fit_amplitude": self.amplitude, "fit_reason": self.reason}


def fit_tail(times, values, errors, window):
    """Fit A t^p to ``values`` inside ``window`` with :func:`power_law_fit_linear`, or say why not.

    The fit takes noisy negative points (it works on the values, not their logarithms), but a power
    law is positive: a window where the tail itself changes sign has no exponent. That is decided
    before fitting, from the data alone: no fit when more than half of the window's points are <= 0
    (the tail is not above zero there), or when any point lies more than
    :data:`SIGNIFICANTLY_NEGATIVE` standard errors below zero.

    Parameters
    ----------
    times, values, errors : array_like
        Lag times (ps), the normalised correlation and its standard errors, of one length.
    window : tuple of float
        (start, end) in ps, inclusive (to 1e-9 ps, so that sampled lags on the edges count).

    Returns
    -------
    TailFit
        Never NaN: where no exponent can be given, ``reason`` says why.

    Raises
    ------
    ValueError
        If the arrays differ in length or ``window`` is not (start, end) with 0 < start < end.
    """
    times, values, errors = (np.asarray(a, dtype=float) for a in (times, values, errors))
    if not times.shape == values.shape == errors.shape or times.ndim != 1:
        raise ValueError(f"values: times, values and errors must be 1-d of one length, got {times.shape}, "
                         f"{values.shape}, {errors.shape}")
    start, end = (float(edge) for edge in window)
    if not 0 < start < end:
        raise ValueError(f"window: must be (start, end) with 0 < start < end ps, got {window!r}")
    inside = (times >= start - 1e-9) & (times <= end + 1e-9)
    t, y, e = times[inside], values[inside], errors[inside]
    n = int(inside.sum())

    def refused(reason):
        return TailFit((start, end), n, reason=reason)

    if n < 3:
        return refused(f"{n} points in the window, a power law needs at least 3")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(e))):
        return refused(f"{int(np.sum(~np.isfinite(y) | ~np.isfinite(e)))} of {n} points are not finite")
    if np.any(e <= 0):
        return refused(f"{int(np.sum(e <= 0))} of {n} points have no positive error")
    non_positive = int(np.sum(y <= 0))
    if 2 * non_positive > n:
        return refused(f"the tail changes sign: {non_positive} of {n} points are <= 0")
    deep = y < -SIGNIFICANTLY_NEGATIVE * e
    if np.any(deep):
        return refused(f"the tail changes sign: negative by more than {SIGNIFICANTLY_NEGATIVE:g} errors at "
                       f"t = {t[deep][0]:g} ps")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an undetermined covariance is caught below, as a reason
            exponent, amplitude, error = power_law_fit_linear(t, y, e)
    except RuntimeError as failure:  # curve_fit did not converge
        return refused(f"least squares did not converge ({failure})")
    if not all(np.isfinite(value) for value in (exponent, amplitude, error)):
        return refused("the fit left the exponent undetermined (singular covariance)")
    return TailFit((start, end), n, exponent, error, amplitude)
