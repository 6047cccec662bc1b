"""The LJ state-point search: the measured D and η of each point against the seed's targets, and the local linear model.

Reads only the stored results of the search, ``validation/results/lj_transport_rho*_T*.json``
(each written by ``validation/lj_transport.py --config validation/scenes/lj_rho*_T*.toml``),
simulates nothing and types in no result (docs/validation.md §2d). For each point: ρ*, the set
and the sampled T (mean over the runs, with its standard error), D (VACF + Yeh–Hummer) and η
(Green–Kubo) with the standard error over the independent runs, and their ratios to the targets
D = 0.0056 nm²/ps and η = 1.74e-4 Pa s. Then the local linear model
ln X = c + a_ρ (ρ* − ρ*₀) + a_T ln(T/T₀) (X = D, η; T the sampled temperature), fitted by
least squares, weighted by the points' errors, over the points (a_ρ is left out when all points
share one density), and the state point at which it puts both targets.

    python validation/lj_state_point.py   (seconds)
"""

import glob
import json
import os

import numpy as np

from openmm_mpc.transport.matching import SEED_DIFFUSION, SEED_VISCOSITY_PA_S

from _common import parser_for

RESULTS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")


def load_points():
    """[dict] of the stored points: rho (ρ*), T_set, T and T_err (sampled, K), D, D_err, eta, eta_err, runs."""
    points = []
    for name in sorted(glob.glob(os.path.join(RESULTS, "lj_transport_rho*_T*.json"))):
        with open(name) as stream:
            result = json.load(stream)
        temperatures = np.array([run["temperature_K"] for run in result["runs"]])
        points.append({"file": os.path.basename(name), "rho": result["reduced"]["rho"],
                       "T_set": result["state"]["temperature_K"], "T": float(temperatures.mean()),
                       "T_err": float(temperatures.std(ddof=1) / np.sqrt(len(temperatures))),
                       "D": result["D_corrected_nm2_per_ps"], "D_err": result["D_corrected_error"],
                       "eta": result["eta_Pa_s"], "eta_err": result["eta_error_Pa_s"], "runs": len(result["runs"])})
    return points


def linear_model(points, key, rho0, temperature0):
    """Weighted least-squares (c, a_ρ or None, a_T, error of a_T, error of a_ρ or None) of ln ``key`` against
    ρ* − ρ*₀ and ln(T/T₀); the errors from the points' own (relative) errors, not from the residuals."""
    rho = np.array([p["rho"] for p in points]) - rho0
    log_t = np.log(np.array([p["T"] for p in points]) / temperature0)
    columns = [np.ones_like(rho), log_t] + ([rho] if np.ptp(rho) > 1e-6 else [])
    design = np.stack(columns, axis=1)
    weights = np.array([p[key] / p[key + "_err"] for p in points])  # 1 / the relative error = 1 / σ(ln X)
    target = np.log([p[key] for p in points])
    coefficients = np.linalg.lstsq(design * weights[:, None], target * weights, rcond=None)[0]
    errors = np.sqrt(np.diag(np.linalg.pinv((design * weights[:, None]).T @ (design * weights[:, None]))))
    has_rho = len(coefficients) > 2
    return (coefficients[0], coefficients[2] if has_rho else None, coefficients[1], errors[1],
            errors[2] if has_rho else None)


def main():
    parser = parser_for(__doc__, progress=False, user_paths=False)
    parser.parse_args()
    points = load_points()
    if not points:
        raise SystemExit(f"no lj_transport_rho*_T*.json in {RESULTS}")
    print("rho*    T_set (K)  T sampled (K)     D (nm2/ps)              eta (1e-4 Pa s)       runs")
    for p in points:
        print(f"{p['rho']:.4f}  {p['T_set']:7.2f}   {p['T']:7.2f} ± {p['T_err']:.2f}   "
              f"{p['D']:.5f} ± {p['D_err']:.5f} ({p['D'] / SEED_DIFFUSION:.3f})   "
              f"{p['eta'] * 1e4:.3f} ± {p['eta_err'] * 1e4:.3f} ({p['eta'] / SEED_VISCOSITY_PA_S:.3f})   {p['runs']}")
    if len(points) < 2:
        return
    rho0, temperature0 = points[0]["rho"], points[0]["T"]
    c_d, rho_d, t_d, t_d_err, rho_d_err = linear_model(points, "D", rho0, temperature0)
    c_eta, rho_eta, t_eta, t_eta_err, rho_eta_err = linear_model(points, "eta", rho0, temperature0)
    print(f"ln D: dlnD/dlnT = {t_d:.3f} ± {t_d_err:.3f}"
          + (f", dlnD/drho* = {rho_d:.2f} ± {rho_d_err:.2f}" if rho_d is not None else ""))
    print(f"ln eta: dln(eta)/dlnT = {t_eta:.3f} ± {t_eta_err:.3f}"
          + (f", dln(eta)/drho* = {rho_eta:.2f} ± {rho_eta_err:.2f}" if rho_eta is not None else ""))
    goal_d, goal_eta = np.log(SEED_DIFFUSION) - c_d, np.log(SEED_VISCOSITY_PA_S) - c_eta
    if rho_d is None:  # one density: the temperature of each target alone
        print(f"at rho* = {rho0:.4f}: D on target at T = {temperature0 * np.exp(goal_d / t_d):.1f} K, "
              f"eta on target at T = {temperature0 * np.exp(goal_eta / t_eta):.1f} K")
        return
    log_t, d_rho = np.linalg.solve([[t_d, rho_d], [t_eta, rho_eta]], [goal_d, goal_eta])
    print(f"both on target at rho* = {rho0 + d_rho:.4f}, T = {temperature0 * np.exp(log_t):.1f} K")


if __name__ == "__main__":
    main()
