"""Where the VACF's sound part is small enough to fit the t^(−3/2) exponent (issue 5, docs §7).

Arithmetic only, from measured inputs: for each system that mpc_sound.py measured (its JSON:
D, ν, and the sound speed c and damping Γ fitted to the longitudinal current at the box's two
smallest wave numbers), the VACF is modelled as the transverse lattice sum plus the longitudinal
one with the damped-sound form,

    C(t)/C(0) = (1/N) Σ_{k≠0} e^{−Dk²t} [(2/3) e^{−νk²t} + (1/3) e^{−Γk²t}(cos ckt + (Γk/c) sin ckt)] + 2/(3N),

in a cubic box of edge L (N = n L³), and in the infinite system (the continuum integrals). The
script fits the exponent of that model in each window, for each box, with both (c, Γ) pairs, so
that a run can be planned with a window where the model's exponent is −1.5 and the box where the
window is clear of the sound. It is a model: for pure MPC the damped-sound form misses the
measured VACF in the 7 nm box (mpc_sound.py: χ² 290 against 30 for the measured mode sum), so
for MPC only its continuum limit, at times where ck ≪ 1/a, is used to choose a window.

    python validation/sound_window.py   (seconds) → validation/results/sound_window.json
"""

import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
from _common import parser_for, replacing, prepare_outputs  # noqa: E402
from mpc_sound import longitudinal_sum  # noqa: E402

from openmm_mpc import Scene  # noqa: E402
from openmm_mpc.transport.tails import periodic_box_tail  # noqa: E402

SYSTEMS = {"mpc": "mpc_sound.json", "w0.25": "mode_sum_w0.25.json", "w0.5": "mode_sum_w0.5.json"}
BOXES_NM = (7.0, 14.0, 33.6)
WINDOWS_PS = ((5.0, 12.0), (6.0, 14.0), (10.0, 25.0), (20.0, 50.0), (30.0, 80.0))


def continuum_model(times, diffusion, nu, speed, damping, number_density):
    """The infinite-system model: transverse (2/(3n))[4π(D+ν)t]^−3/2 plus the longitudinal
    (1/(3n)) ∫d³k/(2π)³ e^{−(D+Γ)k²t} cos ckt = (1/(3n)) [4π(D+Γ)t]^−3/2 (1 − c²t/(2(D+Γ))) e^{−c²t/(4(D+Γ))}
    (the (Γk/c) sin term is dropped: it is smaller by Γk/c, a few per cent at the k that matter)."""
    transverse = 2.0 / (3.0 * number_density) * (4 * np.pi * (diffusion + nu) * times) ** -1.5
    rate = diffusion + damping
    longitudinal = (1.0 / (3.0 * number_density) * (4 * np.pi * rate * times) ** -1.5
                    * (1 - speed**2 * times / (2 * rate)) * np.exp(-speed**2 * times / (4 * rate)))
    return transverse + longitudinal


def exponent(times, values, window):
    inside = (times >= window[0]) & (times <= window[1])
    if np.any(values[inside] <= 0):
        return None  # the model changes sign in the window: no power law there
    return float(np.polyfit(np.log(times[inside]), np.log(values[inside]), 1)[0])


def main():
    prepare_outputs(parser_for(__doc__, progress=False, user_paths=False).parse_args())
    n = Scene.default().state.number_density
    times = np.linspace(0.5, 100.0, 2000)
    results = {}
    for system, name in SYSTEMS.items():
        with open(os.path.join(HERE, "results", name)) as stream:
            measured = json.load(stream)
        diffusion, nu = measured["D_nm2_per_ps"], measured["nu_nm2_per_ps"]
        rows = []
        for sound in measured["sound"]:
            speed, damping = sound["sound_speed_nm_per_ps"], sound["damping_nm2_per_ps"]
            row = {"sound_speed_nm_per_ps": speed, "damping_nm2_per_ps": damping, "from_k_per_nm": sound["k_per_nm"],
                   "continuum": {f"{w[0]:g}-{w[1]:g}": exponent(times, continuum_model(times, diffusion, nu, speed,
                                                                                         damping, n), w)
                                 for w in WINDOWS_PS}}
            for length in BOXES_NM:
                if system == "mpc" or length > 20:  # MPC: continuum only (see the notes); big box: its continuum
                    continue
                particles = n * length**3
                lattice = (periodic_box_tail(times, diffusion, nu, (length,) * 3, particles) + 2 / (3 * particles)
                           + longitudinal_sum(times, diffusion, speed, damping, length, particles,
                                              m_max=int(12 * length / 7)))
                row[f"box_{length:g}_nm"] = {f"{w[0]:g}-{w[1]:g}": exponent(times, lattice, w) for w in WINDOWS_PS}
            rows.append(row)
        results[system] = {"D_nm2_per_ps": diffusion, "nu_nm2_per_ps": nu, "models": rows}
    path = os.path.join(HERE, "results", "sound_window.json")
    with replacing(path), open(path, "w") as stream:
        json.dump(results, stream, indent=1)
    for system, entry in results.items():
        for row in entry["models"]:
            print(f"{system} c = {row['sound_speed_nm_per_ps']:.3f} nm/ps, Γ = {row['damping_nm2_per_ps']:.3f} nm²/ps")
            for key, fits in row.items():
                if isinstance(fits, dict):
                    print(f"  {key:12s} " + "  ".join(f"{w}: {'—' if p is None else f'{p:.2f}'}" for w, p in fits.items()))


if __name__ == "__main__":
    main()
