"""Validation: g(r) in the middle of the LJ slab of the coupled default scene against a fully atomistic box.

Three runs of the default state point (ρ* = 0.8, T = 150 K) in the default 11.2 × 3.5 × 3.5 nm
box, 2,793 particles, native backend:

1. the coupled default scene (``Scene.formula_matched()``) without a buffer force (zero table), MBS
   thermostat, equilibrated from the lattice start and then sampled;
2. the same simulation continued with a buffer force: by default the thermodynamic-force iteration
   of ``openmm-mpc equilibrate`` is run here (the table it measured flattest is used and written
   beside the JSON), or ``--buffer-force-table FILE`` gives a converged table to use instead;
3. the fully atomistic box (slab as wide as the box: stock NonbondedForce, no MPC), equilibrated
   with the velocities rescaled to 150 K every 100 steps, then sampled NVE.

g(r) (``openmm_mpc.analysis.structure.radial_distribution``, r_max = 1.0 nm, bins of 0.02 nm) around the
particles with |x − x_c| ≤ 0.5 nm in the coupled runs, and around all particles in the atomistic
box (it is homogeneous; the same routine). The r_max spheres around the slab's centres reach
0.45 nm into the buffers (w ≥ 0.76 there): those neighbours are counted. Errors: standard errors
over 5 blocks of frames. Reported: max |Δg| over r in [0.25 nm, r_max] (acceptance 0.03, goal 0.02)
with its error, and the density and temperature of the layer of centres.

    python validation/lj_structure.py [--sampling-steps 20000] [--table-iterations 20]   (about 9 minutes)

Longer sampling with the table a previous run wrote (no iteration, about 10 minutes):

    python validation/lj_structure.py --buffer-force-table validation/results/lj_structure_buffer_force.csv \
        --sampling-steps 60000 --out validation/results/lj_structure_long.json \
        --figure docs/figures/lj_structure_long.png

A state-matched check reuses the coupled runs of an earlier result and runs the atomistic box at
the density and temperature measured in the slab (its g scaled by n_atomistic/n_coupled):

    python validation/lj_structure.py --coupled-from validation/results/lj_structure.json \
        --atomistic-density N --atomistic-temperature T --out OTHER.json --figure OTHER.png
"""

import json
import os
import time

import mdtraj
import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc import SlabGeometry
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.run.guard import StabilityGuard
from openmm_mpc.run.output import write_json
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.analysis.structure import radial_distribution, slab_centers
from openmm_mpc.buffer.iteration import read_table, run_iteration, write_table
from openmm_mpc.transport.campaigns.measure import equilibrate_temperature, sample

from _common import parser_for, replacing, prepare_outputs

HERE = os.path.dirname(os.path.abspath(__file__))
ACCEPTANCE, GOAL = 0.03, 0.02


def layer_state(positions, velocities, masses, select, box, half_width, n_blocks):
    """Number density (nm⁻³) and kinetic temperature (K) of the selected particles, with block errors."""
    wrapped = np.mod(positions, box)
    masks = np.array([select(frame, box) for frame in wrapped])
    counts = masks.sum(axis=1)
    twice_kinetic = np.einsum("fn,n,fn->f", masks, masses, np.sum(velocities**2, axis=2))
    blocks = np.array_split(np.arange(len(counts)), n_blocks)
    volume = 2.0 * half_width * box[1] * box[2]
    density = np.array([counts[b].mean() / volume for b in blocks])
    temperature = np.array([twice_kinetic[b].sum() / (3 * BOLTZMANN * counts[b].sum()) for b in blocks])
    return {"number_density_nm3": float(counts.mean() / volume),
            "number_density_error": float(density.std(ddof=1) / np.sqrt(n_blocks)),
            "temperature_K": float(twice_kinetic.sum() / (3 * BOLTZMANN * counts.sum())),
            "temperature_error": float(temperature.std(ddof=1) / np.sqrt(n_blocks)),
            "centres_per_frame": float(counts.mean())}


def measure(name, model, simulation, args, centres_select, layer_select):
    """Sample ``args.sampling_steps`` and return g(r) and the state of the layer of centres."""
    scene = model.scene
    box = np.array(scene.box.lengths)
    frames = args.sampling_steps // args.frame_interval
    start = time.perf_counter()
    positions, velocities, _ = sample(model, simulation, frames, args.frame_interval)
    wall = time.perf_counter() - start
    topology = mdtraj.Topology.from_openmm(model.topology)
    trajectory = mdtraj.Trajectory(positions.astype(np.float32), topology,
                                   unitcell_lengths=np.tile(box, (frames, 1)),
                                   unitcell_angles=np.full((frames, 3), 90.0))
    rdf = radial_distribution(trajectory, args.r_max, args.n_bins, centers=centres_select, n_blocks=args.blocks)
    state = layer_state(positions, velocities, model.masses, layer_select, box, args.half_width, args.blocks)
    box_temperature = np.einsum("n,fn->f", model.masses, np.sum(velocities**2, axis=2)) / (3 * BOLTZMANN * len(model.masses))
    print(f"lj_structure: {name}: {frames} frames in {wall:.0f} s; layer n = {state['number_density_nm3']:.3f} "
          f"nm^-3, T = {state['temperature_K']:.1f} K", flush=True)
    return {"name": name, "frames": frames, "sampling_wall_seconds": wall, "layer": state,
            "box_temperature_K": float(box_temperature.mean()),
            "centres_per_frame": float(rdf.centers_per_frame.mean()), "normalising_density_nm3": rdf.number_density,
            "g": rdf.g, "g_error": rdf.error, "_r": rdf.r.value_in_unit(unit.nanometer)}


def difference(coupled, atomistic, r, r_min):
    """max |Δg| over r >= r_min with the error of Δg in that bin."""
    delta = coupled["g"] - atomistic["g"]
    error = np.hypot(coupled["g_error"], atomistic["g_error"])
    window = r >= r_min
    at = np.flatnonzero(window)[np.argmax(np.abs(delta[window]))]
    return {"max_abs_delta_g": float(abs(delta[at])), "max_abs_delta_g_error": float(error[at]),
            "r_of_max_nm": float(r[at]), "max_abs_delta_g_over_error": float(abs(delta[at]) / error[at]),
            "bins_beyond_3_errors": int(np.sum(np.abs(delta[window]) > 3 * error[window])),
            "bins_in_window": int(window.sum()),
            "meets_acceptance_0.03": bool(abs(delta[at]) <= ACCEPTANCE), "meets_goal_0.02": bool(abs(delta[at]) <= GOAL),
            "delta_g": delta, "delta_g_error": error}


def plot(path, r, atomistic, coupled_runs, r_min, half_width):
    """g(r) of all runs; Δg with a ±2-error band, in full and zoomed to the acceptance band."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (top, middle, bottom) = plt.subplots(3, 1, figsize=(7, 9), sharex=True,
                                                 gridspec_kw={"height_ratios": [3, 2, 2]})
    scaled = f", g × {atomistic['g_scaled_by']:.4f}" if "g_scaled_by" in atomistic else ""
    top.plot(r, atomistic["g"], "k-", lw=1.5, label=f"atomistic box: n = {atomistic['state_point']['number_density_nm3']:.2f} "
             f"nm⁻³, T = {atomistic['box_temperature_K']:.1f} K{scaled}")
    for run, color in zip(coupled_runs, ("C0", "C3")):
        top.plot(r, run["g"], "--", color=color, lw=1.2, label=f"coupled, {run['label']}: layer n = "
                 f"{run['layer']['number_density_nm3']:.2f} nm⁻³, T = {run['layer']['temperature_K']:.1f} K")
        delta, error = run["difference"]["delta_g"], run["difference"]["delta_g_error"]
        for axes in (middle, bottom):
            axes.plot(r, delta, color=color, lw=1.2, label=run["label"])
            axes.fill_between(r, delta - 2 * error, delta + 2 * error, color=color, alpha=0.25, lw=0)
    for axes in (middle, bottom):
        for level, style in ((ACCEPTANCE, ":"), (GOAL, "-.")):
            axes.axhline(level, color="grey", ls=style, lw=0.8)
            axes.axhline(-level, color="grey", ls=style, lw=0.8)
        axes.axhline(0.0, color="k", lw=0.5)
        axes.axvspan(0.0, r_min, color="0.9", lw=0)
        axes.set_ylabel("g_coupled − g_atomistic")
    bottom.set_ylim(-2.5 * ACCEPTANCE, 2.5 * ACCEPTANCE)
    top.set_title(f"centres: |x − x_c| ≤ {half_width} nm (coupled), all particles (atomistic)", fontsize=9)
    top.set_ylabel("g(r)"), top.legend(fontsize=8, loc="lower right")
    middle.legend(fontsize=8, loc="lower right", title="band: ±2 errors", title_fontsize=8)
    bottom.set_title("zoom: acceptance ±0.03 (dotted), goal ±0.02 (dash-dot)", fontsize=9)
    bottom.set_xlabel("r (nm)")
    bottom.set_xlim(0.0, r[-1] + 0.5 * (r[1] - r[0]))
    figure.tight_layout()
    figure.savefig(path, dpi=110)


def run_coupled(scene, layer, args):
    """The coupled runs: without a buffer force, then (unless --no-buffer-force) with one."""
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    simulation.reporters.append(StabilityGuard(model, interval=100))
    progress = StepProgress(args.equilibration_steps + args.sampling_steps, "lj_structure coupled, no buffer force")
    simulation.reporters.append(progress)
    simulation.step(args.equilibration_steps)
    runs = [dict(measure("coupled, no buffer force", model, simulation, args, layer, layer), label="no buffer force")]
    simulation.reporters.remove(progress)
    if args.no_buffer_force:
        return runs, None
    if args.buffer_force_table:
        x, force = read_table(args.buffer_force_table)
        table_info = {"source": os.path.abspath(args.buffer_force_table)}
    else:
        iteration = run_iteration(model, simulation, iterations=args.table_iterations, equilibration_steps=500,
                                  sampling_steps=args.table_sampling_steps, relaxation=1.0,
                                  progress=lambda line: print(f"lj_structure: {line}", flush=True))
        best = iteration.best
        x, force = iteration.grid, best.force
        table_path = os.path.splitext(args.out)[0] + "_buffer_force.csv"
        with replacing(table_path):
            write_table(table_path, x, force)
        table_info = {"source": "iterated here", "written_to": os.path.relpath(table_path, os.path.join(HERE, "..")),
                      "iterations": len(iteration.history), "sampling_steps_per_iteration": args.table_sampling_steps,
                      "table_from_iteration": best.iteration,
                      "table_max_density_deviation_smoothed": best.max_density_deviation,
                      "deviation_per_iteration": [item.max_density_deviation for item in iteration.history]}
    model.buffer_force.set_table(x, force, simulation.context)
    simulation.reporters.append(StepProgress(args.equilibration_steps + args.sampling_steps,
                                             "lj_structure coupled, buffer force"))
    simulation.step(args.equilibration_steps)
    runs.append(dict(measure("coupled, buffer force", model, simulation, args, layer, layer), label="buffer force"))
    return runs, table_info


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--equilibration-steps", type=int, default=5000, help="MD steps before each sampling (default 5000)")
    parser.add_argument("--sampling-steps", type=int, default=20000, help="MD steps sampled per run (default 20000)")
    parser.add_argument("--frame-interval", type=int, default=50, help="MD steps between frames (default 50)")
    parser.add_argument("--buffer-force-table", help="converged buffer-force CSV (openmm-mpc equilibrate) to use "
                                                     "instead of iterating one here")
    parser.add_argument("--table-iterations", type=int, default=20, help="buffer-force iterations (default 20)")
    parser.add_argument("--table-sampling-steps", type=int, default=12000, help="steps sampled per iteration (default 12000)")
    parser.add_argument("--no-buffer-force", action="store_true", help="skip the run with the buffer force")
    parser.add_argument("--half-width", type=float, default=0.5, help="centres: |x - x_c| <= this, nm (default 0.5)")
    parser.add_argument("--r-max", type=float, default=1.0, help="nm (default 1.0)")
    parser.add_argument("--n-bins", type=int, default=50, help="bins in [0, r_max] (default 50)")
    parser.add_argument("--r-min", type=float, default=0.25, help="max |dg| is taken over r >= r_min, nm (default 0.25)")
    parser.add_argument("--blocks", type=int, default=5)
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--atomistic-density", type=float, help="number density of the atomistic box, nm^-3 "
                        "(default: the scene's); its g is then scaled by n_atomistic/n_coupled, so that both "
                        "curves are neighbour densities over the same n")
    parser.add_argument("--atomistic-temperature", type=float, help="temperature of the atomistic box, K "
                                                                    "(default: the scene's)")
    parser.add_argument("--coupled-from", metavar="JSON", help="take the coupled runs from this earlier result "
                                                               "instead of running them (for a state-matched check)")
    parser.add_argument("--out", default=os.path.join(HERE, "results", "lj_structure.json"))
    parser.add_argument("--figure", default=os.path.join(HERE, "..", "docs", "figures", "lj_structure.png"))
    args = parser.parse_args()
    iterated_table = None if args.buffer_force_table or args.no_buffer_force or args.coupled_from else \
        os.path.splitext(args.out)[0] + "_buffer_force.csv"
    prepare_outputs(args, args.out, args.figure, iterated_table)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    started = time.perf_counter()

    coupled_scene = openmm_mpc.Scene.formula_matched().replace(backend="native", seed=args.seed)
    geometry = coupled_scene.geometry
    layer = slab_centers(geometry, args.half_width)
    if args.coupled_from:
        with open(args.coupled_from) as stream:
            earlier = json.load(stream)
        runs = [{key: (np.array(value) if key in ("g", "g_error") else value) for key, value in run.items()
                 if key != "difference"} for run in earlier["coupled"]]
        table_info = earlier["buffer_force_table"]
        if earlier["n_bins"] != args.n_bins or earlier["r_max_nm"] != args.r_max:
            raise SystemExit(f"--coupled-from: {args.coupled_from} has other bins (n_bins, r_max)")
    else:
        runs, table_info = run_coupled(coupled_scene, layer, args)
    state = coupled_scene.state
    atomistic_state = openmm_mpc.StatePoint(args.atomistic_temperature or state.temperature,
                                            args.atomistic_density or state.number_density)
    box_x = coupled_scene.box.lengths[0]
    atomistic_scene = coupled_scene.replace(geometry=SlabGeometry(box_x, 0.0), state=atomistic_state)
    atomistic_model = openmm_mpc.build_model(atomistic_scene)
    atomistic_simulation = atomistic_model.create_simulation()
    atomistic_simulation.reporters.append(StepProgress(args.equilibration_steps + args.sampling_steps,
                                                       "lj_structure fully atomistic"))
    equilibrate_temperature(atomistic_model, atomistic_simulation, args.equilibration_steps)
    atomistic = measure("fully atomistic", atomistic_model, atomistic_simulation, args, None,
                        slab_centers(atomistic_scene.geometry, args.half_width))
    atomistic["state_point"] = {"temperature_K": atomistic_state.temperature,
                                 "number_density_nm3": atomistic_state.number_density,
                                 "n_particles": atomistic_scene.n_particles}
    density_ratio = atomistic["normalising_density_nm3"] / runs[0]["normalising_density_nm3"]
    if abs(density_ratio - 1) > 1e-6:  # (mdtraj keeps the box in float32)
        atomistic["g_scaled_by"] = density_ratio
        atomistic["g"] = atomistic["g"] * density_ratio
        atomistic["g_error"] = atomistic["g_error"] * density_ratio

    r = atomistic.pop("_r")
    for run in runs:
        run.pop("_r", None)
        run["difference"] = difference(run, atomistic, r, args.r_min)
        d = run["difference"]
        print(f"lj_structure: {run['name']}: max |dg| = {d['max_abs_delta_g']:.4f} +- {d['max_abs_delta_g_error']:.4f} "
              f"at r = {d['r_of_max_nm']:.2f} nm", flush=True)
    with replacing(args.figure):
        plot(args.figure, r, atomistic, runs, args.r_min, args.half_width)

    result = {
        "state_point": {"temperature_K": coupled_scene.state.temperature,
                        "number_density_nm3": coupled_scene.state.number_density},
        "n_particles": coupled_scene.n_particles, "box_nm": list(coupled_scene.box.lengths),
        "slab": {"atomistic_width_nm": geometry.atomistic_width, "buffer_width_nm": geometry.buffer_width,
                 "center_nm": geometry.center},
        "centres": f"|x - x_c| <= {args.half_width} nm (coupled); all particles (atomistic)",
        "r_max_nm": args.r_max, "n_bins": args.n_bins, "r_min_for_max_nm": args.r_min, "blocks": args.blocks,
        "equilibration_steps": args.equilibration_steps, "sampling_steps": args.sampling_steps,
        "frame_interval_steps": args.frame_interval, "seed": args.seed, "backend": atomistic_model.backend,
        "coupled_from": args.coupled_from,
        "buffer_force_table": table_info, "acceptance": ACCEPTANCE, "goal": GOAL,
        "r_nm": r, "atomistic": atomistic, "coupled": runs,
        "wall_seconds": time.perf_counter() - started,
    }
    with replacing(args.out):
        write_json(args.out, result)
    summary = {run["name"]: {key: value for key, value in run["difference"].items() if not key.startswith("delta")}
               for run in runs}
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
