"""Which neighbour list for the weighted LJ on the device: a compacted list of the w > 0 atoms or OpenMM's own with a per-atom flag (issue 17).

    python benchmarks/device_lj_list.py [--platform OpenCL|CUDA] [--precision single] [--evaluations 20]

On the 70 × 4.9 × 4.9 nm box of benchmarks/small_fraction.py (34,300 particles of
``Scene.formula_matched()`` after a short warm-up) with slabs whose w > 0 part is f = 0.1, 0.25 and 0.5 of
the box, each force alone in a Context on the platform, time per force evaluation (median of
``--evaluations``, each a ``getState(getForces=True)``, so the forces' download is in every figure
alike) of:

- ``compacted``: the package's WeightedLJForce device kernel (platforms/common/kernels/weightedLJ.cc:
  a cell list of the w > 0 atoms only, rebuilt at every evaluation);
- ``flagged``: OpenMM's own neighbour list and tiles with w as a per-atom parameter, i.e. a
  CustomNonbondedForce with energy w1 w2 4ε((σ/r)¹² − (σ/r)⁶), the same cutoff (what a
  NonbondedUtilities interaction with a flag would cost: every atom is in the tiles);
- ``nonbonded``: OpenMM's NonbondedForce on every atom, the fully atomistic box's force.

One JSON line per f with the three times in ms and ``compacted_over_flagged``.
"""

import json
import statistics
import time

import numpy as np
import openmm
from openmm import unit

import benchtools
import openmm_mpc
from openmm_mpc import PeriodicBox, SlabGeometry
from openmm_mpc.backends import native

FRACTIONS = (0.1, 0.25, 0.5)


def flagged_force(lj, weights):
    """CustomNonbondedForce: w1 w2 times the LJ pair energy, cut off at r_c, w a per-particle parameter."""
    force = openmm.CustomNonbondedForce(f"w1*w2*4*{lj.epsilon}*((({lj.sigma}/r)^6)^2-({lj.sigma}/r)^6)")
    force.addPerParticleParameter("w")
    force.setNonbondedMethod(openmm.CustomNonbondedForce.CutoffPeriodic)
    force.setCutoffDistance(lj.cutoff)
    for w in weights:
        force.addParticle([float(w)])
    return force


def time_force(force, model, positions, platform, properties, evaluations):
    """Median seconds of one evaluation of ``force`` alone."""
    system = benchtools.system_with(model, [force])
    context = openmm.Context(system, openmm.VerletIntegrator(0.001), openmm.Platform.getPlatformByName(platform),
                             properties)
    context.setPositions(positions)
    context.getState(getForces=True)  # compile and build the lists
    times = []
    for _ in range(evaluations):
        start = time.perf_counter()
        context.getState(getForces=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--platform", default="OpenCL", choices=("OpenCL", "CUDA", "HIP"))
    parser.add_argument("--precision", default="single", choices=("single", "mixed", "double"))
    parser.add_argument("--evaluations", type=benchtools.positive_int, default=20)
    args = parser.parse_args()
    properties = {"Precision": args.precision}
    default = openmm_mpc.Scene.formula_matched()
    box = (70.0, 4.9, 4.9)
    base = default.replace(box=PeriodicBox(*box), backend="native")
    # A liquid's positions: the fully atomistic box after a short warm-up on the CPU platform.
    atomistic = openmm_mpc.build_model(base.replace(geometry=SlabGeometry(box[0], 0.0)))
    run = benchtools.Run.of(atomistic.create_simulation("CPU", {"Threads": "2"}))
    benchtools.thermalize(run, base.state.temperature, rounds=3, steps=100)
    positions = run.context.getState(getPositions=True).getPositions(asNumpy=True).value_in_unit(unit.nanometer)
    lj = base.lennard_jones
    for fraction in FRACTIONS:
        geometry = SlabGeometry(fraction * box[0] - 2 * default.geometry.buffer_width, default.geometry.buffer_width)
        scene = base.replace(geometry=geometry)
        model = openmm_mpc.build_model(scene)
        weights = scene.geometry.switching_weight(positions, scene.box.lengths)
        forces = {"compacted": native.weighted_lj_force(lj, 0.05, geometry=scene.geometry),
                  "flagged": flagged_force(lj, weights), "nonbonded": benchtools.plain_nonbonded(scene)}
        ms = {name: 1e3 * time_force(force, model, positions, args.platform, properties, args.evaluations)
              for name, force in forces.items()}
        print(json.dumps({"platform": args.platform, "precision": args.precision, "n_particles": scene.n_particles,
                          "f": round(float(np.mean(weights > 0)), 3),
                          **{f"{name}_ms": round(value, 2) for name, value in ms.items()},
                          "compacted_over_flagged": round(ms["compacted"] / ms["flagged"], 3)}), flush=True)


if __name__ == "__main__":
    benchtools.run_main(main)
