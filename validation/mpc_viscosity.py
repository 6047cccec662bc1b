"""Validation: η (and D) of the MPC fluid alone by periodic forcing, against the SRD formulas.

Three parameter sets of the SRD fluid at 150 K (argon mass), each a pure-MPC cubic box streamed one
MD step per collision (``collision_step_scene``), native collision with the MBS thermostat:

- ``M5``: M = 5 (a = 0.626 nm), 16 steps of 0.01 ps, α = 99°: the M ≈ 5 match to the seed's D, η;
- ``matched``: the default scene's fluid, M = 6.98 (a = 0.70 nm), 30 steps, α = 126.5°;
- ``dense``: M = 10 (a = 0.70 nm), 200 steps (Δt = 2 ps), α = 130°, mean free path λ/a = 0.5.

ν comes from :func:`openmm_mpc.transport.campaigns.shear.measure_viscosity_periodic_forcing` (a body force
A cos(kz) along x kicked once per collision; ν = ln(1 + AΔt/U)/(k²Δt) from the steady amplitude U)
at two box edges (10 and 15 cells: k a = 0.63 and 0.42), to show that ν does not depend on k there.
D comes from :func:`openmm_mpc.transport.campaigns.calibration.measure_pure_mpc` (Green–Kubo over collision
times plus Yeh–Hummer). Errors are standard errors over 5 blocks. Pass: |measured/analytic − 1| ≤ 5%
with an error bar below 5%.

    python validation/mpc_viscosity.py   (about 4 minutes on 2 cores)
"""

import json
import os
import time

import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc import ConstantIdentity, MBSThermostat, PeriodicBox, SlabGeometry, SRDCollision, StatePoint
from openmm_mpc.run.progress import Progress
from openmm_mpc.transport import srd_transport
from openmm_mpc.transport.campaigns.calibration import measure_pure_mpc
from openmm_mpc.transport.campaigns.shear import measure_viscosity_periodic_forcing

from _common import parser_for, replacing, prepare_outputs

TEMPERATURE = 150.0
DENSITY = 0.8 / 0.34**3  # the default state point, nm^-3
SETS = {
    "M5": dict(density=DENSITY, cell_size=(5.0 / DENSITY) ** (1 / 3), interval=16, angle=99.0),
    "matched": dict(density=DENSITY, cell_size=0.7, interval=30, angle=126.5),
    "dense": dict(density=10 / 0.7**3, cell_size=0.7, interval=200, angle=130.0),
}
TOLERANCE = 0.05


def scene_for(name):
    spec = SETS[name]
    edge = 10 * spec["cell_size"]  # the measurements set their own cubic boxes; this one only has to fit the cells
    return openmm_mpc.Scene.default().replace(
        state=StatePoint(TEMPERATURE, spec["density"]), box=PeriodicBox(edge, edge, edge),
        geometry=SlabGeometry(0.0, 0.0), identity=ConstantIdentity(0.0),
        collision=SRDCollision(spec["cell_size"], spec["interval"], spec["angle"] * unit.degree,
                               MBSThermostat(TEMPERATURE)))


def measure(name, collisions, cells, progress, runs):
    scene = scene_for(name)
    spec = SETS[name]
    interval_ps = spec["interval"] * scene.run.time_step
    cells_per_particle_volume = spec["density"] * spec["cell_size"] ** 3
    analytic = srd_transport(spec["cell_size"], interval_ps, spec["angle"] * np.pi / 180, cells_per_particle_volume,
                             scene.lennard_jones.mass, TEMPERATURE)
    row = {"set": name, "particles_per_cell": cells_per_particle_volume, "cell_size_nm": spec["cell_size"],
           "collision_time_ps": interval_ps, "rotation_angle_deg": spec["angle"],
           "mean_free_path_over_a": analytic.mean_free_path / spec["cell_size"],
           "nu_analytic": analytic.kinematic_viscosity, "D_analytic": analytic.diffusion, "viscosity": []}
    for cells_per_edge in cells:
        start = time.perf_counter()
        result = measure_viscosity_periodic_forcing(scene, collisions=collisions, cells_per_edge=cells_per_edge,
                                                    flow_fraction=0.15)
        entry = result.to_json()
        entry.update({"cells_per_edge": cells_per_edge, "k_a": result.wave_number * spec["cell_size"],
                      "nu_over_analytic": entry["nu_nm2_per_ps"] / analytic.kinematic_viscosity,
                      "nu_over_analytic_error": entry["nu_error"] / analytic.kinematic_viscosity,
                      "wall_seconds": time.perf_counter() - start})
        row["viscosity"].append(entry)
        runs.advance()
        progress(f"{name} {cells_per_edge} cells: nu {entry['nu_nm2_per_ps']:.5f} +- {entry['nu_error']:.5f} "
                 f"(analytic {analytic.kinematic_viscosity:.5f}, ratio {entry['nu_over_analytic']:.3f})")
    diffusion = measure_pure_mpc(scene, collisions=3000, cells_per_edge=10)
    runs.advance()
    row.update({"D_measured": diffusion.diffusion, "D_measured_error": diffusion.diffusion_periodic_error,
                "D_over_analytic": diffusion.diffusion / analytic.diffusion})
    ratios = np.array([entry["nu_over_analytic"] for entry in row["viscosity"]])
    errors = np.array([entry["nu_over_analytic_error"] for entry in row["viscosity"]])
    row["nu_passed"] = bool(np.all(np.abs(ratios - 1) <= TOLERANCE) and np.all(errors < TOLERANCE))
    row["D_passed"] = bool(abs(row["D_over_analytic"] - 1) <= TOLERANCE)
    progress(f"{name}: D {diffusion.diffusion:.5f} (analytic {analytic.diffusion:.5f}, "
             f"ratio {row['D_over_analytic']:.3f})")
    return row


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(6, 4))
    for index, row in enumerate(rows):
        for offset, entry in enumerate(row["viscosity"]):
            axis.errorbar(index + 0.15 * (offset - 0.5), entry["nu_over_analytic"],
                          yerr=entry["nu_over_analytic_error"], fmt="o", color=f"C{offset}",
                          label=f"ν, k a = {entry['k_a']:.2f}" if index == 0 else None)
        axis.plot(index + 0.3, row["D_over_analytic"], "s", color="C3", label="D" if index == 0 else None)
    axis.axhspan(1 - TOLERANCE, 1 + TOLERANCE, color="0.9", label="±5%")
    axis.set_xticks(range(len(rows)), [f"{row['set']}\nM = {row['particles_per_cell']:.1f}, "
                                       f"λ/a = {row['mean_free_path_over_a']:.2f}" for row in rows])
    axis.set_ylabel("measured / SRD formula")
    axis.legend(fontsize=8)
    figure.tight_layout()
    with replacing(path):
        figure.savefig(path, dpi=110)


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--sets", nargs="+", default=list(SETS), choices=list(SETS))
    parser.add_argument("--collisions", type=int, default=4000, help="sampled collisions per run (default 4000)")
    parser.add_argument("--cells", type=int, nargs="+", default=[10, 15], help="box edges in cells (default 10 15)")
    parser.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "mpc_viscosity.json"))
    parser.add_argument("--figure", default=os.path.join(os.path.dirname(__file__), "..", "docs", "figures",
                                                         "mpc_viscosity.png"))
    args = parser.parse_args()
    prepare_outputs(args, args.out, args.figure)

    def progress(message):
        print(message, flush=True)

    runs = Progress(len(args.sets) * (len(args.cells) + 1), "mpc_viscosity: run")
    rows = [measure(name, args.collisions, args.cells, progress, runs) for name in args.sets]
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(rows, stream, indent=2)
    plot(rows, args.figure)


if __name__ == "__main__":
    main()
