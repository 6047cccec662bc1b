"""How much solvent the polymer carries with it, coupled box against fully atomistic (issue 15, item 5).

A diagnostic for the centre-of-mass D of validation/solute_structure.py (same boxes, same
``build``): every 1 ps all positions are recorded (unwrapped by summing minimum-image steps) and,
for lags τ of 1–100 ps, the solvent particles within each of ``--radii`` of the polymer's centre of mass at
each time origin give their mean displacement Δs; the polymer's centre of mass gives Δp. The
entrainment E(τ) = ⟨Δp·Δs⟩ / ⟨Δp·Δp⟩ is the fraction of the polymer's displacement that its
neighbourhood shares (hydrodynamic co-motion in a liquid: small and the same in both boxes if the
coupled box's flow around the polymer is right). Also ⟨Δp²⟩/(6τ), the polymer's apparent D at each
lag, and ⟨Δs²⟩/(6τ) of the neighbourhood's mean.

    python validation/solute_entrainment.py --ps 400 --seed 21 --cases coupled:10 coupled:0 coupled:1000 atomistic
    (10 minutes on 1 thread of the loaded 2-core machine; docs/validation.md §11)
"""

import json
import os
import time

import numpy as np
from openmm import unit

from openmm_mpc.physics.geometry import minimum_image
from openmm_mpc.run.progress import StepProgress

from _common import parser_for, prepare_outputs, replacing
from solute_structure import build, start_run

HERE = os.path.dirname(os.path.abspath(__file__))
LAGS_PS = (1, 2, 5, 10, 20, 50, 100)


def trajectory(kind, seed, ps, equilibration_ps, follow_interval, streaming=True):
    """Unwrapped positions every 1 ps (frames × N × 3, nm), the polymer's indices, masses and the box."""
    model = build(kind, seed, follow_interval, streaming)
    simulation = model.create_simulation()
    print(f"{kind}: {type(simulation.integrator).__name__}", flush=True)
    dt = model.scene.run.time_step
    box = np.asarray(model.scene.box.lengths)
    per_frame, start = int(round(1.0 / dt)), int(round(equilibration_ps / dt))
    simulation.reporters.append(StepProgress(start + int(ps) * per_frame, f"solute_entrainment {kind}"))
    start_run(simulation, kind, model.scene, model.masses, start)
    frames, pushes, last = [], [], None
    for _ in range(int(ps)):
        simulation.step(per_frame)
        x = simulation.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        frames.append(x if last is None else frames[-1] + minimum_image(x - last, box))
        pushes.append(buffer_net_force(model, x, box))
        last = x
    return np.array(frames), np.array(pushes), model.solute_indices, model.masses, box


def buffer_net_force(model, x, box):
    """The buffer force's net force on the solvent now (kJ/mol/nm, 3): the table's F(r) along r̂ from the
    region's current centre, summed over the particles strictly inside the shell; zero without a buffer."""
    geometry, table = model.scene.geometry, model.buffer_force
    if table is None or not hasattr(geometry, "atomistic_radius"):
        return np.zeros(3)
    outward = minimum_image(x - np.asarray(geometry.center), box)
    r = np.linalg.norm(outward, axis=1)
    shell = (r > geometry.atomistic_radius) & (r < geometry.outer_radius)
    return (table.force_on(r[shell]) / r[shell]) @ outward[shell]


def buffer_push(frames, pushes, polymer, masses):
    """Per lag τ (ps): the buffer's net force averaged over [t, t + τ] projected on the polymer's
    displacement over the same window, ⟨F̄·Δp̂⟩ (kJ/mol/nm), and its correlation ⟨F̄·Δp⟩/√(⟨F̄²⟩⟨Δp²⟩)."""
    centers = np.einsum("fpk,p->fk", frames[:, polymer], masses[polymer]) / masses[polymer].sum()
    summed = np.vstack([np.zeros(3), np.cumsum(pushes, axis=0)])
    rows = []
    if not np.any(pushes):  # no buffer (the atomistic box)
        return rows
    for lag in (lag for lag in LAGS_PS if lag < len(frames)):
        dp = centers[lag:] - centers[:-lag]
        mean_force = (summed[lag + 1:] - summed[1:-lag]) / lag  # the forces sampled at the window's frames
        along = np.sum(mean_force * dp, axis=1)
        rows.append({"lag_ps": lag, "force_along_polymer_kJ_mol_nm": float(np.mean(along / np.linalg.norm(dp, axis=1))),
                     "correlation": float(np.mean(along) / np.sqrt(np.mean(np.sum(mean_force**2, 1)) * np.mean(np.sum(dp**2, 1)))),
                     "rms_force_kJ_mol_nm": float(np.sqrt(np.mean(np.sum(mean_force**2, 1))))})
    return rows


def entrainment(frames, polymer, masses, box, radius):
    """Per lag (ps): E(τ), the polymer's ⟨Δp²⟩/6τ and the neighbourhood mean's ⟨Δs²⟩/6τ (nm²/ps)."""
    solvent = np.setdiff1d(np.arange(frames.shape[1]), polymer)
    centers = np.einsum("fpk,p->fk", frames[:, polymer], masses[polymer]) / masses[polymer].sum()
    near = np.linalg.norm(minimum_image(frames[:, solvent] - centers[:, None, :], box), axis=2) < radius
    rows = []
    for lag in (lag for lag in LAGS_PS if lag < len(frames)):
        dp = centers[lag:] - centers[:-lag]
        steps = frames[lag:, solvent] - frames[:-lag, solvent]  # origins × solvent × 3
        weights = near[:-lag].astype(float)
        ds = np.einsum("os,osk->ok", weights, steps) / weights.sum(1)[:, None]
        rows.append({"lag_ps": lag, "entrainment": float(np.sum(dp * ds) / np.sum(dp * dp)),
                     "polymer_D_apparent": float(np.mean(np.sum(dp * dp, 1)) / (6 * lag)),
                     "neighbourhood_D_apparent": float(np.mean(np.sum(ds * ds, 1)) / (6 * lag)),
                     "neighbours": float(weights.sum(1).mean())})
    return rows


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--ps", type=float, default=300.0, help="sampled time of each run, ps (default 300)")
    parser.add_argument("--equilibration-ps", type=float, default=50.0)
    parser.add_argument("--seed", type=int, default=21)
    parser.add_argument("--radii", type=float, nargs="+", default=[1.0, 1.5, 2.0],
                        help="neighbourhood radii, nm (default 1.0 1.5 2.0)")
    parser.add_argument("--cases", nargs="+", default=["coupled:10", "atomistic"],
                        help="kinds, the coupled ones as coupled:FOLLOW_INTERVAL, or coupled:FOLLOW_INTERVAL:verlet for "
                             "VerletIntegrator with a CMMotionRemover instead of the streaming integrator "
                             "(default coupled:10 atomistic)")
    parser.add_argument("--out", default=os.path.join(HERE, "results", "solute_entrainment.json"))
    args = parser.parse_args()
    prepare_outputs(args, args.out)
    cases = []
    for case in args.cases:
        kind, interval, integrator = (case.split(":") + ["", ""])[:3]
        started = time.perf_counter()
        frames, pushes, polymer, masses, box = trajectory(kind, args.seed, args.ps, args.equilibration_ps, int(interval or 0),
                                                  streaming=integrator != "verlet")
        by_radius = {str(radius): entrainment(frames, polymer, masses, box, radius) for radius in args.radii}
        push = buffer_push(frames, pushes, polymer, masses)
        cases.append({"case": case, "seed": args.seed, "sampled_ps": args.ps, "lags_by_radius_nm": by_radius,
                      "buffer_push": push, "wall_s": time.perf_counter() - started})
        print(f"{case} buffer push:", " ".join(f"tau {r['lag_ps']}: F.dp^ {r['force_along_polymer_kJ_mol_nm']:.1f} "
              f"corr {r['correlation']:.3f} rms {r['rms_force_kJ_mol_nm']:.1f}" for r in push), flush=True)
        for radius, rows in by_radius.items():
            print(f"{case} r < {radius} nm:", " ".join(f"tau {r['lag_ps']}: E {r['entrainment']:.3f} "
                  f"Dp {r['polymer_D_apparent']:.5f} Ds {r['neighbourhood_D_apparent']:.5f}" for r in rows), flush=True)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump({"cases": cases}, stream, indent=1)


if __name__ == "__main__":
    main()
