"""Validation: D and η of a scene's LJ fluid (default: the built-in scene's state point), by simulation.

The scene's LJ model and state point (``--config``, a scene TOML; default the built-in scene: ρ* =
0.8, T = 150 K) in a fully atomistic cube of edge ``--box`` (default 5.6 nm, 3,574 particles at
the default density), NVE sampling after 5,000 steps of equilibration with the velocities rescaled
to T every 100 steps; one independent run per ``--seeds`` entry (its own initial velocities).
Reduced units (η* = η σ²/√(mε), D* = D √(m/ε)/σ, T* = k_B T/ε, ρ* = ρσ³) are reported too, for
comparison with published LJ results (validation/scenes/lj_triple_point.toml is the triple point).
D by Green–Kubo (VACF) and MSD with the Yeh–Hummer correction for the cube; η by Green–Kubo from
the five shear components of the pressure tensor, its pair virial from the native force where the
plugin is built (``stress_method`` in each run says which). Both use the kinetic temperature sampled
in the run. Errors: standard error over 5 blocks within a run, and over the runs for the combined
value. Results beside the seed's targets D = 0.0056 nm²/ps and η = 1.74e-4 Pa s.

    python validation/lj_transport.py [--frames 20000] [--frame-interval 5] [--seeds 1 2 3]   (about 10 minutes a run)

``--merge A.json B.json ...`` (with the same ``--config``) runs nothing: it pools the runs of earlier
results of that scene (distinct seeds) into ``--out``, so that runs made in parallel combine.
"""

import json
import os

import numpy as np

from openmm_mpc import PeriodicBox, SlabGeometry
from openmm_mpc._units import BOLTZMANN, PASCAL_SECOND_PER_MD_VISCOSITY
from openmm_mpc.run.workflow import load_scene
from openmm_mpc.transport.matching import SEED_DIFFUSION, SEED_VISCOSITY_PA_S
from openmm_mpc.transport.campaigns.measure import measure_transport

from _common import parser_for, replacing, prepare_outputs


def combined(runs, key):
    """Mean over the runs of ``key`` and its standard error (the runs are independent); None for one run."""
    values = np.array([run[key] for run in runs])
    error = float(values.std(ddof=1) / np.sqrt(len(values))) if len(values) > 1 else None
    return float(values.mean()), error


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--config", help="scene TOML whose LJ model and state point are measured (default: built-in)")
    parser.add_argument("--box", type=float, help="edge of the cubic box, nm (default: the --config scene's box "
                                                  "where it is a cube, else 5.6)")
    parser.add_argument("--frames", type=int, default=20000)
    parser.add_argument("--frame-interval", type=int, default=5)
    parser.add_argument("--max-lag", type=float, default=10.0, help="Green–Kubo integration limit, ps")
    parser.add_argument("--seeds", type=int, nargs="+", default=[2024], help="one independent run per seed")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "lj_transport.json"))
    parser.add_argument("--merge", nargs="+", metavar="RESULT",
                        help="pool the runs of these earlier results of the --config scene into --out; run nothing")
    args = parser.parse_args()
    prepare_outputs(args, args.out)
    base = load_scene(args.config)
    lengths = base.box.lengths
    box = args.box or (lengths[0] if args.config and lengths[0] == lengths[1] == lengths[2] else 5.6)
    runs = merged_runs(args.merge, base, box) if args.merge else []
    for seed in [] if args.merge else args.seeds:
        scene = base.replace(box=PeriodicBox(box, box, box), geometry=SlabGeometry(box, 0.0),
                             buffer_force_table=None, region_change=None, seed=seed)
        run = measure_transport(scene, "lj", frames=args.frames, frame_interval=args.frame_interval,
                                equilibration=5000, max_lag_ps=args.max_lag)
        runs.append({"seed": seed, **run})
        print(f"seed {seed}: T {run['temperature_K']:.2f} K, D {run['D_corrected_nm2_per_ps']:.5f} nm2/ps, "
              f"eta {run['eta_Pa_s']:.4g} +- {run['eta_error_Pa_s']:.2g} Pa s ({run['stress_method']})", flush=True)
    result = summary(base, box, runs)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(result, stream, indent=2)
    print(json.dumps({key: value for key, value in result.items() if key != "runs"}, indent=2))


def merged_runs(paths, base, box):
    """The runs of earlier results (``paths``) of the scene ``base`` in a cube of edge ``box``; SystemExit
    naming the file whose scene differs or whose seed repeats one already taken."""
    runs = []
    for path in paths:
        with open(path) as stream:
            earlier = json.load(stream)
        if (earlier["state"] != base.state.to_dict() or earlier["lennard_jones"] != base.lennard_jones.to_dict()
                or earlier["box_nm"] != box):
            raise SystemExit(f"--merge: {path} is not a result of this --config scene (state, LJ model or box)")
        for run in earlier["runs"]:
            if run["seed"] in {taken["seed"] for taken in runs}:
                raise SystemExit(f"--merge: seed {run['seed']} of {path} is already in an earlier file")
            runs.append(run)
    return runs


def summary(base, box, runs):
    """The result written: the runs, their combined D and η (standard error over the runs), reduced units."""
    diffusion, diffusion_error = combined(runs, "D_corrected_nm2_per_ps")
    eta, eta_error = combined(runs, "eta_Pa_s")
    lj = base.lennard_jones
    reduced_eta = eta / PASCAL_SECOND_PER_MD_VISCOSITY * lj.sigma**2 / np.sqrt(lj.mass * lj.epsilon)
    return {"state": base.state.to_dict(), "lennard_jones": lj.to_dict(), "box_nm": box,
            "n_particles": runs[0]["n_particles"],
            "reduced": {"T": BOLTZMANN * base.state.temperature / lj.epsilon,
                        "rho": base.state.number_density * lj.sigma**3,
                        "eta": reduced_eta,
                        "eta_error": None if eta_error is None else reduced_eta * eta_error / eta,
                        "D": diffusion * np.sqrt(lj.mass / lj.epsilon) / lj.sigma},
            "D_corrected_nm2_per_ps": diffusion, "D_corrected_error": diffusion_error,
            "eta_Pa_s": eta, "eta_error_Pa_s": eta_error,
            "target_D_nm2_per_ps": SEED_DIFFUSION, "target_eta_Pa_s": SEED_VISCOSITY_PA_S,
            "D_corrected_over_target": diffusion / SEED_DIFFUSION, "eta_over_target": eta / SEED_VISCOSITY_PA_S,
            "runs": runs}

if __name__ == "__main__":
    main()
