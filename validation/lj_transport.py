"""Validation: D and η of the LJ fluid at the default state point (ρ* = 0.8, T = 150 K), by simulation.

A cubic 5.6 nm box (3,574 particles, fully atomistic: stock NonbondedForce), NVE sampling after
5,000 steps of equilibration with the velocities rescaled to T every 100 steps.
D by Green–Kubo (VACF) and MSD, with the Yeh–Hummer correction for the cubic box; η by
Green–Kubo from the off-diagonal stress (kinetic + pair virial, NumPy with a periodic k-d tree).
Errors: standard error over 5 blocks. Results beside the seed's targets D = 0.0056 nm²/ps and
η = 1.74e-4 Pa s.

    python validation/lj_transport.py [--frames 20000] [--frame-interval 5]   (about 10 minutes)
"""

import json
import os

import openmm_mpc
from openmm_mpc import PeriodicBox, SlabGeometry
from openmm_mpc.transport.matching import SEED_DIFFUSION, SEED_VISCOSITY_PA_S
from openmm_mpc.transport.campaigns.measure import measure_transport

from _common import parser_for, replacing, prepare_outputs


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--frames", type=int, default=20000)
    parser.add_argument("--frame-interval", type=int, default=5)
    parser.add_argument("--max-lag", type=float, default=10.0, help="Green–Kubo integration limit, ps")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "lj_transport.json"))
    args = parser.parse_args()
    prepare_outputs(args, args.out)
    scene = openmm_mpc.Scene.default().replace(box=PeriodicBox(5.6, 5.6, 5.6), geometry=SlabGeometry(5.6, 0.0))
    result = measure_transport(scene, "lj", frames=args.frames, frame_interval=args.frame_interval,
                               equilibration=5000, max_lag_ps=args.max_lag)
    result.update({"target_D_nm2_per_ps": SEED_DIFFUSION, "target_eta_Pa_s": SEED_VISCOSITY_PA_S,
                   "D_corrected_over_target": result["D_corrected_nm2_per_ps"] / SEED_DIFFUSION,
                   "eta_over_target": result["eta_Pa_s"] / SEED_VISCOSITY_PA_S})
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(result, stream, indent=2)
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
