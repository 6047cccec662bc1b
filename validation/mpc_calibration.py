"""Validation: can the MPC fluid's *measured* D meet the target while its η stays matched? (issue 4)

The kinetic D formula misses the collective contribution at small mean free path, so the analytic
match gives an MPC fluid that diffuses faster than asked. Two measurements:

1. ``match_mpc_to_measured`` from the default scene (a = 0.7 nm, fixed by the box): since issue 14
   item 3 the model-searched sets confirmed by measured D and η (the recorded
   mpc_calibration.json is from the earlier loop that corrected only the D target).
2. A scan over particles per cell M (cell size free): for each M the analytic match to
   (D_goal, η_target) for D_goal = 0.0056 and 0.0046, and the measured D and ν.

Each measurement: pure MPC, cubic box of 9–10 cells, one MD step per collision, D from the
Green–Kubo sum over collision times + Yeh–Hummer (analytic η), ν from the transverse current at
k = 2π/L; errors over 5 blocks.

    python validation/mpc_calibration.py   (about 4 minutes)  → validation/results/mpc_calibration.json
"""

import json
import os

from openmm import unit

import openmm_mpc
from openmm_mpc import PeriodicBox, SlabGeometry, SRDCollision
from openmm_mpc.run.progress import Progress
from openmm_mpc.transport import MatchingError, match_mpc_to_targets
from openmm_mpc.transport.campaigns.calibration import measure_pure_mpc
from openmm_mpc.transport.campaigns.confirm import match_mpc_to_measured
from openmm_mpc.transport.matching import SEED_DIFFUSION, SEED_VISCOSITY_PA_S

from _common import parser_for, replacing, prepare_outputs

TARGET_ETA = SEED_VISCOSITY_PA_S * unit.pascal * unit.second


def calibration_from_default():
    scene = openmm_mpc.Scene.formula_matched()
    history = []
    try:
        match_mpc_to_measured(scene, SEED_DIFFUSION, TARGET_ETA, progress=history.append)
        outcome = "converged"
    except MatchingError as error:
        outcome = f"stopped: {error}"
    return {"outcome": outcome, "iterations": history}


def scan_particles_per_cell(values=(5.0, 7.0, 10.0), goals=(SEED_DIFFUSION, 0.0046)):
    scene = openmm_mpc.Scene.formula_matched()
    density = scene.state.number_density
    rows, runs = [], Progress(len(values) * len(goals), "mpc_calibration scan: run")
    for particles_per_cell in values:
        for goal in goals:
            row = {"particles_per_cell": particles_per_cell, "D_goal_nm2_per_ps": goal}
            try:
                matched = match_mpc_to_targets(density, scene.state.temperature, scene.lennard_jones.mass,
                                               scene.run.time_step, diffusion=goal, shear_viscosity=TARGET_ETA,
                                               min_particles_per_cell=particles_per_cell,
                                               max_particles_per_cell=particles_per_cell)
            except MatchingError as error:
                rows.append({**row, "analytic_match": str(error)})
                runs.advance()
                continue
            length = 9 * matched.cell_size
            candidate = scene.replace(box=PeriodicBox(length, length, length), geometry=SlabGeometry(0.0, 0.0),
                                      collision=SRDCollision(matched.cell_size, matched.collision_interval,
                                                             matched.rotation_angle * unit.radian,
                                                             scene.collision.thermostat))
            measured = measure_pure_mpc(candidate, collisions=2000, cells_per_edge=9)
            rows.append({**row, **matched.to_json(),
                         "nu_analytic_nm2_per_ps": matched.shear_viscosity / (density * scene.lennard_jones.mass),
                         "D_measured_nm2_per_ps": measured.diffusion,
                         "D_measured_periodic_nm2_per_ps": measured.diffusion_periodic,
                         "D_measured_error": measured.diffusion_periodic_error,
                         "D_measured_over_target": measured.diffusion / SEED_DIFFUSION,
                         "collective_excess_nm2_per_ps": measured.diffusion - matched.diffusion,
                         "nu_measured_nm2_per_ps": measured.kinematic_viscosity,
                         "nu_measured_error": measured.kinematic_viscosity_error})
            print(json.dumps(rows[-1]), flush=True)
            runs.advance()
    return rows


def main():
    prepare_outputs(parser_for(__doc__, user_paths=False).parse_args())
    result = {"calibration_from_default": calibration_from_default(), "scan": scan_particles_per_cell()}
    path = os.path.join(os.path.dirname(__file__), "results", "mpc_calibration.json")
    with replacing(path), open(path, "w") as stream:
        json.dump(result, stream, indent=2, default=float)
    print(json.dumps(result["calibration_from_default"], indent=1, default=float))


if __name__ == "__main__":
    main()
