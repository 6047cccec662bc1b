"""What the LJ-cell thermostat costs the slab's dynamics and structure (issue 5, docs §3b).

Runs the default scene with its shipped buffer-force table twice from the same start, once with the
default thermostat (colliding and buffer cells) and once with ``MBSThermostat(atomistic_cells=True)``
(the LJ region's cells rescaled too), and compares, with the Pareto benchmark's estimators
(benchmarks/pareto.py): the self-diffusion coefficient of particles starting in the middle of the
LJ slab and deep in the MPC region (2–5 ps MSD slope), g(r) in the slab's middle, and the
kinetic temperature of the slab. Frames every 0.5 ps; errors from 10 blocks (5 for g(r)).

    python validation/atomistic_thermostat.py [--steps 30000] [--seed 7]   (about 2 minutes)
"""

import json
import os
import sys

import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc import ProfileReporter
from openmm_mpc.run.progress import StepProgress

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "benchmarks"))
from pareto import FrameRecorder, structure_and_diffusion  # noqa: E402

from _common import parser_for, replacing, prepare_outputs  # noqa: E402


def run(atomistic_cells, steps, seed):
    scene = openmm_mpc.Scene.default_with_buffer_force()
    collision = scene.collision
    scene = scene.replace(collision=collision.replace(thermostat=collision.thermostat.replace(
        atomistic_cells=atomistic_cells)), seed=seed)
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    label = "atomistic cells" if atomistic_cells else "default"
    simulation.reporters.append(StepProgress(5000 + steps, f"atomistic_thermostat {label}"))
    simulation.step(5000)
    frames, profile = FrameRecorder(50), ProfileReporter(model, 100)
    simulation.reporters += [frames, profile]
    simulation.step(steps)
    gr, diffusion = structure_and_diffusion(model, frames.frames, 0.5)
    profiles = profile.profiles()
    weight = scene.geometry.switching_weight(scene.geometry.points_at(profiles["x_nm"]), scene.box.lengths)
    slab_temperature = float(np.mean(profiles["temperature_K"][weight == 1.0]))
    return gr, diffusion, slab_temperature


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--steps", type=int, default=30000)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--out", default=os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                                      "atomistic_thermostat.json"))
    args = parser.parse_args()
    prepare_outputs(args, args.out)
    results = {}
    for atomistic_cells in (False, True):
        gr, diffusion, slab_temperature = run(atomistic_cells, args.steps, args.seed)
        results[atomistic_cells] = gr
        key = "atomistic_cells" if atomistic_cells else "default"
        results[key] = {"D_lj_slab_nm2_per_ps": diffusion["lj"][0], "D_lj_slab_error": diffusion["lj"][1],
                        "D_mpc_region_nm2_per_ps": diffusion["mpc"][0], "D_mpc_region_error": diffusion["mpc"][1],
                        "lj_slab_T_K": slab_temperature}
        print(key, json.dumps(results[key]), flush=True)
    r = results[False].r.value_in_unit(unit.nanometer)
    window = (r >= 0.25) & (r <= 1.0)
    summary = {"steps": args.steps, "seed": args.seed, "default": results["default"],
               "atomistic_cells": results["atomistic_cells"],
               "D_lj_slab_relative_change": results["atomistic_cells"]["D_lj_slab_nm2_per_ps"]
               / results["default"]["D_lj_slab_nm2_per_ps"] - 1,
               "gr_max_abs_difference": float(np.max(np.abs(results[True].g - results[False].g)[window])),
               "gr_difference_noise": float(np.max(np.hypot(results[True].error, results[False].error)[window]))}
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(summary, stream, indent=1)
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
