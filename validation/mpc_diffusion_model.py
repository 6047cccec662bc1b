"""Validation: the model of the measured MPC D (kinetic + k_B T/(6π (η + ρ_m D) c a)) against runs (issue 14, item 3).

For parameter sets at the default scene's density and temperature with M = n a³ from 3 to 20 and
several collision intervals and angles: η by periodic forcing and D by Green–Kubo + Yeh–Hummer (with
that η) in a pure-MPC cube of 10 cells (:func:`openmm_mpc.transport.campaigns.confirm.measure_mpc_transport`).
The radius factor c is fitted to all sets (and, as a check, to all but each one in turn); the model
D uses the measured η. The SRD formula's η is compared with the measured one.

    python validation/mpc_diffusion_model.py                 (1 hour on a loaded 2-core machine)
    python validation/mpc_diffusion_model.py --from-results  (seconds: refit the stored measurements)
        → validation/results/mpc_diffusion_model.json
"""

import json
import os
import time

import numpy as np

import openmm_mpc
from openmm_mpc._units import PASCAL_SECOND_PER_MD_VISCOSITY
from openmm_mpc.run.progress import Progress
from openmm_mpc.transport.analytic import srd_transport
from openmm_mpc.transport.campaigns.confirm import candidate_scene, measure_mpc_transport
from openmm_mpc.transport.diffusion_model import fit_radius_per_cell, measured_diffusion_model

from _common import parser_for, prepare_outputs, replacing

#: (M, collision interval in MD steps, α in degrees): small to large cells, short to long intervals.
SETS = [(3, 12, 115.0), (4, 19, 132.5), (5, 27, 152.0), (5, 60, 90.0), (7, 30, 126.5), (10, 48, 170.0),
        (13, 20, 100.0), (20, 71, 175.0)]


def measure_sets(scene, collisions, sets=SETS):
    n, T, m, dt = (scene.state.number_density, scene.state.temperature, scene.lennard_jones.mass,
                   scene.run.time_step)
    rows, runs = [], Progress(len(sets), "mpc_diffusion_model: set")
    for M, interval, alpha_deg in sets:
        a = (M / n) ** (1 / 3)
        alpha = np.radians(alpha_deg)
        start = time.perf_counter()
        measured = measure_mpc_transport(candidate_scene(scene, a, interval, alpha), diffusion_collisions=collisions,
                                         viscosity_collisions=collisions)
        formula = srd_transport(a, interval * dt, alpha, M, m, T)
        rows.append({"particles_per_cell": M, "cell_size_nm": a, "collision_interval_steps": interval,
                     "collision_time_ps": interval * dt, "rotation_angle_deg": alpha_deg,
                     "mean_free_path_over_a": formula.mean_free_path / a,
                     "D_kinetic_nm2_per_ps": formula.diffusion, "eta_formula_Pa_s": formula.shear_viscosity_pascal_second,
                     "D_measured_nm2_per_ps": measured.diffusion, "D_measured_error": measured.diffusion_error,
                     "D_measured_periodic_nm2_per_ps": measured.diffusion_periodic,
                     "eta_measured_Pa_s": measured.shear_viscosity * PASCAL_SECOND_PER_MD_VISCOSITY,
                     "eta_measured_error_Pa_s": measured.shear_viscosity_error * PASCAL_SECOND_PER_MD_VISCOSITY,
                     "eta_measured_over_formula": measured.shear_viscosity / formula.shear_viscosity,
                     "box_length_nm": measured.box_length, "n_particles": measured.n_particles,
                     "collisions": collisions, "wall_seconds": time.perf_counter() - start})
        runs.advance(note=f"M {M}: D {measured.diffusion:.5f}, eta/formula {rows[-1]['eta_measured_over_formula']:.3f}")
    return rows


def model_rows(rows, temperature, mass, number_density):
    """Fit c to all rows and to all but each row; the model D of each row with its measured η."""
    for row in rows:
        row["_eta_md"] = row["eta_measured_Pa_s"] / PASCAL_SECOND_PER_MD_VISCOSITY
    columns = {key: np.array([row[key] for row in rows]) for key in
               ("cell_size_nm", "D_kinetic_nm2_per_ps", "D_measured_nm2_per_ps", "_eta_md")}
    fit = lambda keep: fit_radius_per_cell(columns["cell_size_nm"][keep], columns["D_kinetic_nm2_per_ps"][keep],
                                           columns["D_measured_nm2_per_ps"][keep], columns["_eta_md"][keep],
                                           temperature, number_density * mass)
    everything = np.ones(len(rows), bool)
    c_all = fit(everything)
    for index, row in enumerate(rows):
        one = np.zeros(len(rows), bool)
        one[index] = True
        args = (row["cell_size_nm"], row["collision_time_ps"], np.radians(row["rotation_angle_deg"]),
                row["particles_per_cell"], mass, temperature)
        c_without = fit(~one)
        model = measured_diffusion_model(*args, shear_viscosity=row["_eta_md"], radius_per_cell=c_all)[0]
        model_formula_eta = measured_diffusion_model(*args, radius_per_cell=c_all)[0]
        left_out = measured_diffusion_model(*args, shear_viscosity=row["_eta_md"], radius_per_cell=c_without)[0]
        row.update({"radius_per_cell_this_set": fit(one), "D_model_nm2_per_ps": float(model),
                    "D_model_over_measured": float(model / row["D_measured_nm2_per_ps"]),
                    "D_model_formula_eta_over_measured": float(model_formula_eta / row["D_measured_nm2_per_ps"]),
                    "radius_per_cell_without_this_set": c_without,
                    "D_model_left_out_over_measured": float(left_out / row["D_measured_nm2_per_ps"])})
    return c_all


def main():
    parser = parser_for(__doc__, user_paths=False)
    parser.add_argument("--collisions", type=int, default=8000, help="sampled collisions per run (default 8000)")
    parser.add_argument("--from-results", action="store_true",
                        help="refit the model to the measurements stored in the results file (no runs)")
    args = parser.parse_args()
    prepare_outputs(args)
    scene = openmm_mpc.Scene.formula_matched()
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", "mpc_diffusion_model.json")
    start = time.perf_counter()
    if args.from_results:
        with open(out) as stream:
            stored = json.load(stream)
        rows, measuring_seconds = stored["sets"], stored["wall_seconds"]
    else:
        rows = measure_sets(scene, args.collisions)
        measuring_seconds = time.perf_counter() - start
    c_all = model_rows(rows, scene.state.temperature, scene.lennard_jones.mass, scene.state.number_density)
    for row in rows:
        del row["_eta_md"]
    result = {"number_density_per_nm3": scene.state.number_density, "temperature_K": scene.state.temperature,
              "radius_per_cell_fit": c_all,
              "max_model_miss": max(abs(row["D_model_over_measured"] - 1) for row in rows),
              "max_left_out_miss": max(abs(row["D_model_left_out_over_measured"] - 1) for row in rows),
              "max_eta_formula_miss": max(abs(row["eta_measured_over_formula"] - 1) for row in rows),
              "wall_seconds": measuring_seconds, "sets": rows}
    with replacing(out):
        with open(out, "w") as handle:
            json.dump(result, handle, indent=2)
    print(json.dumps({key: value for key, value in result.items() if key != "sets"}, indent=1))


if __name__ == "__main__":
    main()
