"""Validation: D and η of the MPC fluid alone, measured, against the SRD formulas (docs/theory.md §6.1).

Two parameter sets: the matched default (M ≈ 7, a = 0.70 nm, Δt = 0.30 ps, α = 126.5°, λ/a ≈ 0.08)
and a denser one with a longer mean free path (M = 10, Δt = 2.0 ps, α = 130°, λ/a ≈ 0.5).
Each is run as a pure-MPC scene of the package (OpenMM VerletIntegrator streaming, NumPy
collisions) in the default 11.2 × 3.5 × 3.5 nm box; velocities are sampled once per collision.

- D by Green–Kubo: with ballistic streaming between collisions, D = Δt [C(0)/2 + Σ_{n≥1} C(nΔt)]
  exactly (the trapezoid over collision times), with C the VACF per component; and from the MSD slope.
- η by the transverse current j(k, t) = Σ m v_y e^{ikx}, k = 2π/L_x: C_j(t) = C_j(0) e^{−ν k² t}.
- Errors: standard error over 5 consecutive blocks.

    python validation/mpc_transport.py [--collisions N] [--out validation/results]   (about 8 minutes)
"""

import json
import os
import time

import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc.run.progress import Progress
from openmm_mpc import MBSThermostat, PeriodicBox, SlabGeometry, SRDCollision, StatePoint
from openmm_mpc.transport import srd_transport
from openmm_mpc.transport.campaigns.measure import sample
from openmm_mpc.transport.estimators import (autocorrelation_complex, einstein_diffusion, green_kubo_diffusion,
                                             transverse_current, transverse_current_viscosity, velocity_autocorrelation)

from _common import parser_for, replacing, prepare_outputs

SETS = {
    "matched": dict(density=0.8 / 0.34**3, interval=30, angle=126.5, collisions=20000),
    "dense": dict(density=10 / 0.7**3, interval=200, angle=130.0, collisions=5000),
}


def scene_for(name):
    spec = SETS[name]
    base = openmm_mpc.Scene.default()
    return base.replace(state=StatePoint(150.0, spec["density"]), box=PeriodicBox(11.2, 3.5, 3.5),
                        geometry=SlabGeometry(0.0, 0.0),
                        collision=SRDCollision(0.7, spec["interval"], spec["angle"] * unit.degree, MBSThermostat(150.0)),
                        backend="reference")


def measure(name, collisions, n_blocks=5):
    scene = scene_for(name)
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    interval = scene.collision.collision_interval
    simulation.step(20 * interval)
    n = scene.n_particles
    start = time.perf_counter()
    positions, velocities, _ = sample(model, simulation, collisions, interval,
                                      progress=Progress(collisions * interval, f"mpc_transport {name}: step"))
    wall = time.perf_counter() - start
    dt = interval * scene.run.time_step
    box = np.array(scene.box.lengths)
    M = n / np.prod(scene.cells_per_edge)
    analytic = srd_transport(0.7, dt, scene.collision.rotation_angle, M, scene.lennard_jones.mass, 150.0)
    k = 2 * np.pi / box[0]
    nu_k2 = analytic.kinematic_viscosity * k**2
    current_lag = int(min(collisions // n_blocks - 1, max(10, round(1.5 / (nu_k2 * dt)))))  # to ~e^-1.5
    vacf_lag = int(min(collisions // n_blocks - 1, max(20, round(40 * analytic.diffusion / (dt * 0.03)))))
    d_gk = green_kubo_diffusion(velocities, dt, vacf_lag, n_blocks)
    d_msd = einstein_diffusion(positions, dt, max(2, vacf_lag // 2), 2 * vacf_lag, n_blocks)
    nu = transverse_current_viscosity(positions, velocities, model.masses, box, dt, current_lag, n_blocks=n_blocks)
    mass_density = model.masses.sum() / np.prod(box)
    vacf = velocity_autocorrelation(velocities, vacf_lag)
    current = transverse_current(positions, velocities, model.masses, box[0])
    tcaf = np.real(autocorrelation_complex(current, current_lag))
    return {
        "set": name, "n_particles": n, "particles_per_cell": M, "collision_time_ps": dt,
        "rotation_angle_deg": SETS[name]["angle"], "mean_free_path_over_a": analytic.mean_free_path / 0.7,
        "collisions_sampled": collisions, "wall_seconds": wall,
        "vacf_integration_collisions": vacf_lag, "tcaf_fit_collisions": current_lag,
        "D_analytic_nm2_per_ps": analytic.diffusion,
        "D_vacf_nm2_per_ps": d_gk.value, "D_vacf_error": d_gk.error,
        "D_msd_nm2_per_ps": d_msd.value, "D_msd_error": d_msd.error,
        "nu_analytic_nm2_per_ps": analytic.kinematic_viscosity,
        "nu_tcaf_nm2_per_ps": nu.value, "nu_tcaf_error": nu.error,
        "eta_analytic_Pa_s": analytic.shear_viscosity_pascal_second,
        "eta_tcaf_Pa_s": nu.value * mass_density * 1.66053906660e-6,
        "eta_tcaf_error_Pa_s": nu.error * mass_density * 1.66053906660e-6,
        "D_relative_deviation": d_gk.value / analytic.diffusion - 1,
        "eta_relative_deviation": nu.value / analytic.kinematic_viscosity - 1,
        "_vacf": (vacf / vacf[0]).tolist(), "_tcaf": (tcaf / tcaf[0]).tolist(), "_nu_k2": nu_k2, "_dt": dt,
    }


def plot(results, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(1, 2, figsize=(10, 4))
    for result, color in zip(results, ("C0", "C3")):
        dt = result["_dt"]
        t = np.arange(len(result["_tcaf"])) * dt
        axes[0].semilogy(np.arange(len(result["_vacf"])) * dt, np.maximum(result["_vacf"], 1e-6), color=color,
                         label=f"{result['set']}: D = {result['D_vacf_nm2_per_ps']:.4g} (analytic {result['D_analytic_nm2_per_ps']:.4g})")
        axes[1].semilogy(t, result["_tcaf"], "o", ms=2, color=color, label=f"{result['set']} measured")
        axes[1].semilogy(t, np.exp(-result["_nu_k2"] * t), "-", color=color, lw=1, label=f"{result['set']}: analytic ν")
    axes[0].set_xlabel("t (ps)"), axes[0].set_ylabel("VACF / VACF(0)"), axes[0].legend(fontsize=7)
    axes[1].set_xlabel("t (ps)"), axes[1].set_ylabel("transverse current ACF / ACF(0)"), axes[1].legend(fontsize=7)
    figure.tight_layout()
    with replacing(path):
        figure.savefig(path, dpi=110)


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--collisions", type=int, help="collisions sampled per set (default: 20000 matched, 5000 dense)")
    parser.add_argument("--sets", nargs="+", default=list(SETS), choices=list(SETS))
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results"))
    parser.add_argument("--figure", default=os.path.join(os.path.dirname(__file__), "..", "docs", "figures", "mpc_transport.png"))
    args = parser.parse_args()
    out = os.path.join(args.out, "mpc_transport.json")
    prepare_outputs(args, out, args.figure)
    os.makedirs(args.out, exist_ok=True)
    results = [measure(name, args.collisions or SETS[name]["collisions"]) for name in args.sets]
    plot(results, args.figure)
    public = [{key: value for key, value in result.items() if not key.startswith("_")} for result in results]
    with replacing(out), open(out, "w") as stream:
        json.dump(public, stream, indent=2)
    for result in public:
        print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
