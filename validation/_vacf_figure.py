"""The VACF-tail figures of validation/vacf_tails.py, drawn from a run or from its stored results.

Each system gets two panels, one above the other:

- log–log: |C(t)/C(0)|, with the points where C < 0 drawn open and red (a log axis cannot show a
  sign, so it is marked), the continuum and periodic-box predictions, the fit window shaded and
  the fitted power law drawn across it;
- linear: the compensated t^{3/2} C(t)/C(0) with its zero line. A t^(−3/2) tail is flat there and a
  sign change is plain; the continuum prediction is the horizontal line.

The panel title carries the fitted exponent with its error (the block spread where the run stored
one, else the fit's) or ``no fit: reason`` (:class:`openmm_mpc.transport.tails.TailFit`), and the
amplitude over the periodic-box prediction.
"""

import json
import os

import numpy as np

from openmm_mpc.transport.tails import fit_tail


def entries_from_results(path):
    """The systems of a stored vacf_tails run (``path``: its JSON; the curves from ``*_curves.npz`` beside it).

    Returns
    -------
    list of dict
        One per system: its JSON record plus ``t``, ``c``, ``err``, ``continuum``, ``lattice`` arrays.

    Raises
    ------
    ValueError
        If the curves file is missing (the runs before curves were stored cannot be redrawn).
    """
    curves_path = os.path.splitext(path)[0] + "_curves.npz"
    if not os.path.isfile(curves_path):
        raise ValueError(f"results: {path} has no curves file {os.path.basename(curves_path)} beside it; "
                         "that run cannot be redrawn")
    with open(path) as stream:
        records = json.load(stream)
    curves = np.load(curves_path)
    entries = []
    for record in records:
        name = record["system"]
        entry = dict(record)
        entry.update({key: np.asarray(curves[f"{name}_{key}"], dtype=float)
                      for key in ("t", "c", "err", "continuum", "lattice")})
        entry["source"] = os.path.basename(path)
        entries.append(entry)
    return entries


def refit(entry):
    """The :class:`~openmm_mpc.transport.tails.TailFit` of ``entry``'s C + 2/(3N) in its stored window."""
    return fit_tail(entry["t"], entry["c"] + entry["k0_offset"], entry["err"], entry["fit_window_ps"])


def _title(entry, fit):
    block = entry.get("exponent_error_blocks")
    spread = fit.ok and block is not None and np.isfinite(block)  # a spread of blocks or runs, not the fit's own
    error_kind = entry.get("exponent_error_kind", "blocks") if spread else "fit"
    label = fit.label(block if spread else None)
    if fit.ok:
        label += f" [{error_kind}]"
    box = entry["box_nm"][0]
    amplitude = entry.get("amplitude_over_periodic_prediction")
    amp = "" if amplitude is None else (f", A/A_pred {amplitude:.2f} ± {entry.get('amplitude_error', float('nan')):.2f}"
                                        if np.isfinite(entry.get("amplitude_error", np.nan)) else
                                        f", A/A_pred {amplitude:.2f}")
    temperature = f", {entry['temperature_K']:.0f} K" if "temperature_K" in entry else ""
    return f"{entry['system']} ({box:g} nm box, {entry['sampled_ps']:g} ps{temperature})\n{label}{amp}"


def plot_tails(entries, path, suptitle=None):
    """Draw ``entries`` (from :func:`entries_from_results` or a run) into ``path``; returns the fits."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = min(3, len(entries))
    rows = int(np.ceil(len(entries) / columns))
    figure, axes = plt.subplots(2 * rows, columns, figsize=(4.6 * columns, 6.4 * rows), squeeze=False,
                                gridspec_kw={"height_ratios": [1.25, 1.0] * rows})
    fits = []
    for index, entry in enumerate(entries):
        row, column = divmod(index, columns)
        log_axis, lin_axis = axes[2 * row, column], axes[2 * row + 1, column]
        t, c, err = entry["t"], entry["c"], entry["err"]
        continuum, lattice = entry["continuum"], entry["lattice"]
        fit = refit(entry)
        fits.append(fit)
        window = entry["fit_window_ps"]
        late = t > 0
        positive, negative = late & (c > 0), late & (c < 0)
        log_axis.errorbar(t[positive], c[positive], yerr=err[positive], fmt=".", ms=2, lw=0.4, color="k",
                          label="measured C > 0")
        log_axis.errorbar(t[negative], -c[negative], yerr=err[negative], fmt="o", ms=2.5, mfc="none", lw=0.4,
                          color="C3", label="measured C < 0 (|C| shown)")
        log_axis.loglog(t[late], continuum[late], "C0-", lw=1, label="continuum (2/3n)[4π(D+ν)t]^-3/2")
        log_axis.loglog(t[late], lattice[late], "C2--", lw=1, label="periodic box, k ≠ 0")
        for axis in (log_axis, lin_axis):
            axis.axvspan(*window, color="0.88", zorder=0, label=f"fit window {window[0]:g}–{window[1]:g} ps")
        inside = late & (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
        if fit.ok:  # the fit is to C + 2/(3N): drawn as the model of C
            model = fit.amplitude * t[inside] ** fit.exponent - entry["k0_offset"]
            shown = model > 0
            log_axis.loglog(t[inside][shown], model[shown], color="C1", lw=2, alpha=0.8,
                            label=f"fit A t^p − 2/(3N), p = {fit.exponent:.2f}")
            lin_axis.plot(t[inside], model * t[inside] ** 1.5, color="C1", lw=2, alpha=0.8)
        log_axis.set_xlim(0.1, t[-1]), log_axis.set_ylim(1e-5, 1.0)
        log_axis.set_title(_title(entry, fit), fontsize=7.5)
        log_axis.set_ylabel("|C(t)/C(0)|")
        log_axis.legend(fontsize=5.5, loc="lower left")
        compensated = slice(np.searchsorted(t, 0.5), None)
        scale = t[compensated] ** 1.5
        lin_axis.errorbar(t[compensated], c[compensated] * scale, yerr=err[compensated] * scale, fmt=".", ms=2,
                          lw=0.4, color="k")
        lin_axis.plot(t[compensated], continuum[compensated] * scale, "C0-", lw=1)
        lin_axis.plot(t[compensated], lattice[compensated] * scale, "C2--", lw=1)
        lin_axis.axhline(0.0, color="0.3", lw=0.6)
        level = float(np.nanmax(continuum[compensated] * scale))
        lin_axis.set_ylim(-1.2 * level, 2.5 * level)
        lin_axis.set_xlim(0.5, t[-1])
        lin_axis.set_xlabel("t (ps)"), lin_axis.set_ylabel(r"$t^{3/2}\,C(t)/C(0)$ (ps$^{3/2}$), linear axis")
    for index in range(len(entries), rows * columns):
        row, column = divmod(index, columns)
        axes[2 * row, column].set_visible(False), axes[2 * row + 1, column].set_visible(False)
    if suptitle:
        figure.suptitle(suptitle, fontsize=8)
    figure.tight_layout(rect=(0, 0, 1, 0.985 if suptitle else 1))
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return fits
