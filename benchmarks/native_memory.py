"""Peak memory (RSS) of a coupled box on the native backend, N ≈ 128,000 and 1,000,000.

    python benchmarks/native_memory.py [--n 128000 1000000] [--quick]

Each N runs in a fresh subprocess: ``openmm_mpc.Scene.formula_matched()`` with only the box and the slab
changed (``scene.replace``): a cubic box of the whole number of 0.7 nm cells nearest to holding N
particles at the default density (so N is approximate), a slab whose w > 0 region (atomistic part plus the
default 1.4 nm buffers) is a quarter of the box; the native model (WeightedLJForce + BufferForce +
MPCCollisionForce, default cap and collision), CPU platform, 2 threads, 3 steps. Prints the peak RSS
of the process and, for scale, that of the same process before the Context is created (the model:
start state, System, Topology). The kinetic T after each of the 3 steps must stay within ±5% of
150 K (``benchtools``: why that band); a box that leaves it is named and the script exits with status 1.

``--quick``: N ≈ 128,000 only.
"""

import json
import os
import subprocess
import sys

import benchtools

CHILD = r"""
import json, resource, sys
import benchtools, openmm_mpc
from openmm_mpc import PeriodicBox, SlabGeometry
default = openmm_mpc.Scene.formula_matched()
a, buffer_width = default.collision.cell_size, default.geometry.buffer_width
edge = a * max(1, round((int(sys.argv[1]) / default.state.number_density) ** (1 / 3) / a))
scene = default.replace(box=PeriodicBox(edge, edge, edge), backend="native",
                        geometry=SlabGeometry(max(0.0, 0.25 * edge - 2 * buffer_width), buffer_width))
model = openmm_mpc.build_model(scene)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
run = benchtools.Run.of(model.create_simulation(properties={"Threads": "2"}))
temperatures = run.sampled_steps(3, 3)
print(json.dumps({"n": scene.n_particles, "edge_nm": edge, "temperatures_K": temperatures,
                  "target_K": scene.state.temperature, "before_context_MiB": before / 1024,
                  "peak_MiB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def main():
    parser = benchtools.Parser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=benchtools.positive_int, nargs="+", default=[128000, 1000000],
                        help="approximate particle numbers")
    parser.add_argument("--quick", action="store_true", help="N = 128,000 only")
    args = parser.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    log = None
    for n in ([128000] if args.quick else args.n):
        # run in benchmarks/: the child then imports benchtools, and the installed package, not the source tree
        out = subprocess.run([sys.executable, "-c", CHILD, str(n)], capture_output=True, text=True, cwd=here)
        if out.returncode:
            sys.exit(f"FAILED: N = {n}: {(out.stderr.strip().splitlines() or ['no output'])[-1]}")
        result = json.loads(out.stdout.strip().splitlines()[-1])
        log = log or benchtools.TemperatureLog(result["target_K"])
        for temperature in result["temperatures_K"]:
            log.add(f"N={result['n']}", [temperature])
        print(f"N = {result['n']:>8} (cubic box {result['edge_nm']:.1f} nm): peak RSS {result['peak_MiB']:.0f} MiB "
              f"(before the Context: {result['before_context_MiB']:.0f} MiB)")
    log.check()


if __name__ == "__main__":
    benchtools.run_main(main)
