"""Validation (issues 5, 15): density and temperature profiles across the buffer, with block errors.

Runs the default scene, or one whose box is ``--box-factor`` times longer along x (the same LJ slab
and buffers in the middle, more MPC fluid around them), or the scene of a TOML file (``--config``,
e.g. validation/scenes/sphere.toml: an atomistic sphere), with a buffer-force table, and measures
the density and kinetic-temperature profiles in the geometry's own bins (about σ/2 wide along a
slab's x; shells of equal volume in a sphere's r). The table is, by ``--table``:

- ``shipped`` (default): the table iterated for the default scene (openmm_mpc/data/), moved with the
  slab's centre when the box is longer: the force depends only on the distance from the slab, and
  the fluid outside the buffers is the same;
- ``none``: no buffer force, to show what it fixes;
- a CSV path: any table written by ``openmm-mpc equilibrate`` (for ``--config``: one iterated
  for that scene, e.g. ``openmm-mpc equilibrate --config validation/scenes/sphere.toml``).

The run is cut into ``--blocks`` blocks (each a new ProfileReporter); the profile is the mean over
blocks and the error of each bin is the standard error over blocks (blocks of 100 ps or more are
much longer than the density's correlation time). With ``--subdivide N`` each bin is sampled as N
equal sub-bins (σ/8 with N = 4: a structure of period σ is resolved) and the JSON gets those too;
the bins of the result are their groups of N (the same bins, the same numbers). Pass:
max |ρ/ρ0 − 1| ≤ 2% and max |T/T0 − 1| ≤ 2%.

    python validation/profiles.py --box-factor 4 --ps 2000   (about 12 minutes on 2 cores)
    python validation/profiles.py --config validation/scenes/sphere.toml --table TABLE.csv --ps 5000
"""

import json
import os
import time

import numpy as np
import openmm
from openmm import unit

import openmm_mpc
from openmm_mpc.run.progress import StepProgress
from openmm_mpc import PeriodicBox, ProfileReporter, SlabGeometry
from openmm_mpc.run.guard import StabilityGuard
from openmm_mpc.scene.scene import DEFAULT_BUFFER_FORCE_TABLE
from openmm_mpc.buffer.iteration import read_table, write_table

from _common import minimum_image_expressions, parser_for, replacing, prepare_outputs

TOLERANCE = 0.02


def thermostatting_atomistic_cells(scene):
    """``scene`` with its collision thermostat acting in the atomistic cells too (--atomistic-thermostat)."""
    if scene.collision.thermostat is None:
        raise SystemExit("--atomistic-thermostat: the scene's collision has no thermostat")
    return scene.replace(collision=scene.collision.replace(
        thermostat=scene.collision.thermostat.replace(atomistic_cells=True)))


def scene_for(box_factor, table, table_out, atomistic_thermostat=False, config=None):
    if config is not None:
        if box_factor != 1 or table == "shipped":
            raise SystemExit("--config: takes --table none or a table CSV of its own, and no --box-factor")
        scene = openmm_mpc.Scene.from_toml(config).replace(buffer_force_table=None, region_change=None)
        scene = thermostatting_atomistic_cells(scene) if atomistic_thermostat else scene
        return scene if table == "none" else scene.replace(buffer_force_table=table)
    base = openmm_mpc.Scene.default()
    if atomistic_thermostat:
        base = thermostatting_atomistic_cells(base)
    length = base.box.lengths[0] * box_factor
    scene = base.replace(box=PeriodicBox(length, *base.box.lengths[1:]),
                         geometry=SlabGeometry(base.geometry.atomistic_width, base.geometry.buffer_width))
    if table == "none":
        return scene
    if table == "shipped":
        x, force = read_table(DEFAULT_BUFFER_FORCE_TABLE)
        x = x.value_in_unit(unit.nanometer) + (scene.geometry.center - base.geometry.center)
        force = force.value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
        # Zero outside the default box's span, on the long box's own grid.
        grid = np.linspace(0.0, length, int(round(length / 0.01)) + 1)
        inside = (grid >= x[0]) & (grid <= x[-1])
        moved = np.where(inside, np.interp(grid, x, force), 0.0)
        with replacing(table_out):
            write_table(table_out, grid, moved)
        return scene.replace(buffer_force_table=table_out)
    return scene.replace(buffer_force_table=table)


def radial_force(path, scene, n_particles):
    """``--edge-force``: U(r) = −∫F dr of the table at ``path`` (zero from its last node on, so continuous
    where it ends), r the minimum-image distance to the sphere's centre (a cubic box), on every particle."""
    if not hasattr(scene.geometry, "atomistic_radius"):
        raise SystemExit("--edge-force: needs a sphere scene (--config)")
    r, force = read_table(path, coordinate="r")  # the project's reader, which checks the header
    r, force = r.value_in_unit(unit.nanometer), force.value_in_unit(unit.kilojoule_per_mole / unit.nanometer)
    energy = -np.concatenate([[0.0], np.cumsum(0.5 * (force[1:] + force[:-1]) * np.diff(r))])
    energy -= energy[-1]
    box = scene.box.lengths[0]
    images = minimum_image_expressions(scene.geometry.center, box)
    extra = openmm.CustomCompoundBondForce(1, "edge_u(sqrt(dx*dx + dy*dy + dz*dz)); " + images)
    extra.addTabulatedFunction("edge_u", openmm.Continuous1DFunction(energy.tolist(), float(r[0]), float(r[-1])))
    for index in range(n_particles):
        extra.addBond([index], [])
    return extra


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--box-factor", type=int, default=1, help="box length along x over the default's (default 1)")
    parser.add_argument("--table", default="shipped", help="shipped, none, or a table CSV (default shipped)")
    parser.add_argument("--config", help="a scene TOML to run instead of the default (its own table by --table)")
    parser.add_argument("--ps", type=float, default=2000.0, help="sampled time, ps (default 2000)")
    parser.add_argument("--equilibration-ps", type=float, default=200.0, help="time before sampling (default 200)")
    parser.add_argument("--blocks", type=int, default=10)
    parser.add_argument("--subdivide", type=int, default=1,
                        help="sample each bin as this many equal sub-bins, also written to the JSON (default 1)")
    parser.add_argument("--atomistic-thermostat", action="store_true",
                        help="also thermostat the LJ region's cells (MBSThermostat(atomistic_cells=True))")
    parser.add_argument("--edge-force", default=None, metavar="CSV",
                        help="a prototype, not a part of the package (sphere scenes): an extra radial force F(r) "
                             "about the centre on every particle, from a table r_nm,force_kJ_per_mol_nm such as "
                             "edge_fine_step.py --reach writes for the core's edge (about twice the run's time)")
    parser.add_argument("--out", help="JSON path (default validation/results/profiles_x{factor}_{table}.json)")
    parser.add_argument("--figure", help="figure path (default docs/figures/profiles_x{factor}_{table}.png)")
    args = parser.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    label = (os.path.splitext(os.path.basename(args.config))[0] if args.config else f"x{args.box_factor}")
    label += f"_{args.table if args.table in ('shipped', 'none') else 'table'}"
    label += "_atomistic_thermostat" if args.atomistic_thermostat else ""
    out = args.out or os.path.join(here, "results", f"profiles_{label}.json")
    figure = args.figure or os.path.join(here, "..", "docs", "figures", f"profiles_{label}.png")
    prepare_outputs(args, out, figure)
    scene = scene_for(args.box_factor, args.table, os.path.join(here, "results", f"profiles_{label}_table.csv"),
                      args.atomistic_thermostat, args.config)
    model = openmm_mpc.build_model(scene)
    if args.edge_force:
        model.system.addForce(radial_force(args.edge_force, scene, model.system.getNumParticles()))
    simulation = model.create_simulation()
    simulation.reporters.append(StabilityGuard(model, interval=100))
    dt = scene.run.time_step
    simulation.reporters.append(StepProgress(int(round(args.equilibration_ps / dt)) + int(round(args.ps / dt)),
                                             f"profiles {label}"))
    start = time.perf_counter()
    simulation.step(int(round(args.equilibration_ps / dt)))
    block_steps = int(round(args.ps / dt / args.blocks))
    if args.subdivide < 1:
        raise SystemExit("--subdivide: must be >= 1")
    n_bins = scene.profile_bin_count
    densities, temperatures, fine_densities, fine_temperatures = [], [], [], []
    for block in range(args.blocks):
        profile = ProfileReporter(model, 100, n_bins=n_bins * args.subdivide)
        simulation.reporters.append(profile)
        simulation.step(block_steps)
        simulation.reporters.remove(profile)
        profiles = profile.profiles()
        fine_densities.append(profiles["number_density_nm3"])
        fine_temperatures.append(profiles["temperature_K"])
        # Sub-bins of equal volume: a bin's density is their mean, its temperature their count-weighted mean.
        density = profiles["number_density_nm3"].reshape(n_bins, args.subdivide)
        densities.append(density.mean(1))
        if args.subdivide == 1:
            temperatures.append(profiles["temperature_K"])
        else:
            sub_temperature = profiles["temperature_K"].reshape(n_bins, args.subdivide)
            temperatures.append(np.where(density > 0, density * sub_temperature, 0.0).sum(1) / density.sum(1))
        print(f"block {block + 1}/{args.blocks}: max |rho/rho0 - 1| "
              f"{np.max(np.abs(np.mean(densities, 0) / scene.state.number_density - 1)):.4f} so far, "
              f"{time.perf_counter() - start:.0f} s", flush=True)
    x = ProfileReporter(model, 1, n_bins=n_bins).bin_centers
    densities, temperatures = np.array(densities), np.array(temperatures)
    n0, t0 = scene.state.number_density, scene.state.temperature
    density, density_error = densities.mean(0), densities.std(0, ddof=1) / np.sqrt(args.blocks)
    temperature, temperature_error = temperatures.mean(0), temperatures.std(0, ddof=1) / np.sqrt(args.blocks)
    weight = scene.geometry.switching_weight(scene.geometry.points_at(x), scene.box.lengths)
    result = {
        "box_factor": args.box_factor, "config": args.config, "geometry": scene.geometry.to_dict(),
        "table": args.table, "edge_force": args.edge_force, "atomistic_thermostat": args.atomistic_thermostat, "box_nm": list(scene.box.lengths),
        "n_particles": scene.n_particles, "sampled_ps": args.ps, "blocks": args.blocks,
        "wall_seconds": time.perf_counter() - start,
        "max_abs_density_deviation": float(np.max(np.abs(density / n0 - 1))),
        "max_abs_temperature_deviation": float(np.max(np.abs(temperature / t0 - 1))),
        "median_density_error_relative": float(np.median(density_error / n0)),
        "median_temperature_error_relative": float(np.median(temperature_error / t0)),
        "atomistic_region_density_deviation": float(np.mean(density[weight == 1.0]) / n0 - 1),
        "atomistic_region_temperature_K": float(np.mean(temperature[weight == 1.0])),
        "mpc_region_temperature_K": float(np.mean(temperature[weight == 0.0])),
        "coordinate": scene.geometry.coordinate_name, f"{scene.geometry.coordinate_name}_nm": x.tolist(),
        "density_nm3": density.tolist(), "density_error_nm3": density_error.tolist(),
        "temperature_K": temperature.tolist(), "temperature_error_K": temperature_error.tolist(),
        "bin_volume_nm3": float(profile.bin_volume) * args.subdivide, "subdivide": args.subdivide,
    }
    if args.subdivide > 1:
        result.update({f"sub_bin_{scene.geometry.coordinate_name}_nm": profile.bin_centers.tolist(),
                       "sub_bin_density_nm3": np.mean(fine_densities, 0).tolist(),
                       "sub_bin_density_error_nm3": (np.std(fine_densities, 0, ddof=1) / np.sqrt(args.blocks)).tolist(),
                       "sub_bin_temperature_K": np.mean(fine_temperatures, 0).tolist()})
    result["passed"] = bool(result["max_abs_density_deviation"] <= TOLERANCE
                            and result["max_abs_temperature_deviation"] <= TOLERANCE)
    with replacing(out), open(out, "w") as stream:
        json.dump(result, stream, indent=1)
    plot(result, scene, figure)
    print(json.dumps({key: value for key, value in result.items() if not isinstance(value, list)}, indent=1))


def plot(result, scene, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.array(result[f"{result.get('coordinate', 'x')}_nm"])
    figure, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for axis, key, target, label in ((axes[0], "density", scene.state.number_density, "ρ / ρ0"),
                                     (axes[1], "temperature", scene.state.temperature, "T / T0")):
        values = np.array(result[f"{key}_nm3" if key == "density" else "temperature_K"])
        errors = np.array(result[f"{key}_error_nm3" if key == "density" else "temperature_error_K"])
        if key == "density" and "sub_bin_density_nm3" in result:
            axis.plot(result[f"sub_bin_{result['coordinate']}_nm"], np.array(result["sub_bin_density_nm3"]) / target,
                      color="C1", lw=0.6, label=f"{result['subdivide']} sub-bins per bin")
            axis.legend(loc="lower left", fontsize=7)
        axis.errorbar(x, values / target, yerr=errors / target, fmt=".", ms=3, lw=0.8)
        axis.axhspan(1 - TOLERANCE, 1 + TOLERANCE, color="0.9", zorder=0)
        axis.set_ylabel(label)
        twin = axis.twinx()
        twin.plot(x, scene.geometry.switching_weight(scene.geometry.points_at(x), scene.box.lengths), color="0.6", lw=0.8)
        twin.set_ylabel("w", color="0.6")
    where = (f"{os.path.basename(result['config'])}" if result.get("config") else f"box ×{result['box_factor']} along x")
    axes[0].set_title(f"{where}, table: {result['table']}, {result['sampled_ps']:.0f} ps; "
                      f"max |Δρ/ρ0| = {result['max_abs_density_deviation']:.3f}, "
                      f"max |ΔT/T0| = {result['max_abs_temperature_deviation']:.3f}", fontsize=9)
    axes[1].set_xlabel(f"{result.get('coordinate', 'x')} (nm)" + (", shells of equal volume" if result.get("coordinate") == "r" else ""))
    figure.tight_layout()
    with replacing(path):
        figure.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
