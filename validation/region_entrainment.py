"""Validation (issue 15, the polymer's excess D): does a region that moves drag the fluid inside it?

The solvent of examples/polymer_in_sphere.py without the polymer (the earlier default fluid in a
7.0 nm box, the example's atomistic sphere with a 0.7 nm buffer and its buffer-force table: R = 2.3 nm,
2.0 nm before the fourteenth session, which ``--config validation/scenes/polymer_sphere_tight.toml``
gives; native backend, streaming integrator). After 20 ps with the region still, its centre moves along x at a
constant ``--speed`` v (a :class:`~openmm_mpc.run.region_path.RegionPath`, updated every
``--interval`` steps, as a region following a solute is). Every 0.1 ps the mean v_x is taken of
the particles in the atomistic core (r < R), in the buffer shell and outside, r measured from the
region's current centre.

If the moving region carried its core fluid along, the core's mean v_x would be κ v with κ > 0, and
a region that follows a solute would push the solute on along its own motion (an excess D of about
1/(1 − κ)). Each seed is run at +v and at −v from the same start: κ = (u₊ − u₋) / (2 v), in which
the start's own drift, the same in both, cancels. The error is the spread of κ over the seeds.

    python validation/region_entrainment.py --seeds 1 2 3 4 --speed 0.05 [--remove-buffer-net-force] [--table-scale S]
    python validation/region_entrainment.py --config validation/scenes/polymer_sphere_wide.toml --out F.json
    python validation/region_entrainment.py --remove-buffer-net-force --lag-time 0.35 --out F.json
    (about 90 s per run on one thread, about 3 times that with --lag-time; two runs per seed)

``--lag-time τ`` tries a correction (a prototype, not a part of the package): the potential
U_i = τ v·F(r_i) on every particle, F(r) = F(r) r̂ the buffer-force table about the region's centre
and v the region's velocity. It is the one-parameter form, linear in v, that a lag of the fluid's
pressure behind its changing identity would call for (δp ∝ v·∇p, which the static table does not
balance); its sign and size are measured here, not derived. It is evaluated for every particle (a
``CustomCompoundBondForce`` of one-particle bonds), hence the cost. ``--lag-shape switching`` puts
the smooth shape −(∫F dr) ∂w/∂r in place of F(r) there: the same potential step across the shell,
without the table's structure at the core's edge. The package has both shapes in the plugin
(``--motion-correction-time τ --motion-correction-shape switching``), in the BufferForce kernel.
"""

import json
import os
import sys
import time

import numpy as np
import openmm
from openmm import unit

import openmm_mpc
from openmm_mpc.buffer.motion_correction import MOTION_CORRECTION_SHAPES
from openmm_mpc.run.region_path import RegionPath

from _common import minimum_image_expressions, parser_for, prepare_outputs, replacing

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "examples"))
from polymer_in_sphere import polymer_scene  # noqa: E402

SAMPLE_INTERVAL = 10  # MD steps between samples (0.1 ps)


class ZoneVelocities:
    """Reporter: the mean v_x of the core (r < R), shell (R ≤ r < R + W) and outside, about the region's
    centre now; and the core's density over n0, minus 1, and the shell's asymmetry along x,
    (n(x > 0) − n(x < 0)) / n of its particles, x measured from the centre."""

    def __init__(self, model):
        self.model = model
        self.box = np.asarray(model.scene.box.lengths, dtype=float)
        self.rows = []
        self.density_rows = []

    def describeNextReport(self, simulation):
        return {"steps": SAMPLE_INTERVAL - simulation.currentStep % SAMPLE_INTERVAL, "periodic": False,
                "include": ["positions", "velocities"]}

    def report(self, simulation, state):
        geometry = self.model.scene.geometry
        positions = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        velocities = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        offset = positions - np.asarray(geometry.center)
        offset -= self.box * np.round(offset / self.box)
        r = np.linalg.norm(offset, axis=1)
        core = r < geometry.atomistic_radius
        shell = ~core & (r < geometry.atomistic_radius + geometry.buffer_width)
        outside = ~core & ~shell
        self.rows.append([velocities[zone, 0].mean() for zone in (core, shell, outside)])
        core_volume = 4.0 / 3.0 * np.pi * geometry.atomistic_radius**3
        self.density_rows.append([core.sum() / core_volume / self.model.scene.state.number_density - 1.0,
                                  np.sign(offset[shell, 0]).mean()])


class LagPotential:
    """The ``--lag-time`` prototype: U_i = τ v·F(r_i) on every particle, F the table about the region's
    centre; a reporter that moves its centre with the region every ``interval`` steps."""

    PARAMETERS = ("lag_cx", "lag_cy", "lag_cz")

    def __init__(self, model, lag_time, velocity, interval, shape="table"):
        box = model.scene.box.lengths[0]
        images = minimum_image_expressions(self.PARAMETERS, box)
        expression = ("lag_time*table(r)*(lag_vx*dx + lag_vy*dy + lag_vz*dz)/r; r = sqrt(dx*dx + dy*dy + dz*dz) + 1e-9; "
                      + images)
        self.force = openmm.CustomCompoundBondForce(1, expression)
        table = model.buffer_force
        values = table.table
        if shape == "switching":  # the table's potential step, spread over the shell as -dw/dr
            geometry = model.scene.geometry
            slope = -np.gradient(geometry.switching_weight(geometry.points_at(table.grid), model.scene.box.lengths),
                                 table.grid)
            values = np.trapezoid(table.table, table.grid) * slope / np.trapezoid(slope, table.grid)
        self.force.addTabulatedFunction("table", openmm.Continuous1DFunction(
            [float(value) for value in values], float(table.grid[0]), float(table.grid[-1])))
        for name, value in (("lag_time", lag_time), ("lag_vx", velocity[0]), ("lag_vy", velocity[1]),
                            ("lag_vz", velocity[2])):
            self.force.addGlobalParameter(name, value)
        for name, value in zip(self.PARAMETERS, model.scene.geometry.center):
            self.force.addGlobalParameter(name, value)
        for index in range(model.system.getNumParticles()):
            self.force.addBond([index], [])
        model.system.addForce(self.force)
        self.model, self.interval = model, interval

    def describeNextReport(self, simulation):
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False, "include": []}

    def report(self, simulation, state):
        for name, value in zip(self.PARAMETERS, self.model.scene.geometry.center):
            simulation.context.setParameter(name, value)


def run(seed, speed, ps, interval, remove_net_force, table_scale=1.0, config=None, lag_time=0.0, correction_time=0.0,
        lag_shape="table", correction_shape="table"):
    """One run; returns the time-mean v_x of core, shell and outside (nm/ps) and the wall time.
    ``table_scale`` multiplies the buffer-force table (0: none, to tell its part from the weights'
    and collisions'; the density is then not flat); ``lag_time`` (ps) adds :class:`LagPotential`."""
    base = polymer_scene(1) if config is None else openmm_mpc.Scene.from_toml(config)
    scene = base.replace(seed=seed, backend="native", platform="CPU", mpc_streaming=True, threads=1)
    model = openmm_mpc.build_model(scene)
    model.buffer_force.motion_correction_time = correction_time  # the plugin's BufferForce.setMotionCorrection
    model.buffer_force.set_motion_correction_shape(correction_shape)  # and its field G (setMotionCorrectionTable)
    lag = LagPotential(model, lag_time, (speed, 0.0, 0.0), interval, lag_shape) if lag_time else None
    simulation = model.create_simulation()
    if table_scale != 1.0:
        table = model.buffer_force
        table.set_table(table.grid, table_scale * table.table, simulation.context)
    if remove_net_force:
        model.buffer_force.force.setRemoveNetForce(True)
        model.buffer_force.force.updateParametersInContext(simulation.context)
    simulation.step(int(round(20.0 / scene.run.time_step)))
    start = np.asarray(model.scene.geometry.center, dtype=float)
    start_time = simulation.currentStep * scene.run.time_step

    def center_at(time):
        return tuple(start + np.array([speed * (time.value_in_unit(unit.picosecond) - start_time), 0.0, 0.0]))

    RegionPath(model, center_at, interval=interval).attach(simulation)
    if lag is not None:  # after the path, so that it reads the centre just moved
        simulation.reporters.append(lag)
    probe = ZoneVelocities(model)
    simulation.reporters.append(probe)
    wall = time.perf_counter()
    simulation.step(int(round(ps / scene.run.time_step)))
    return np.mean(probe.rows, axis=0), np.mean(probe.density_rows, axis=0), time.perf_counter() - wall


def main():
    parser = parser_for(__doc__, progress=False)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--speed", type=float, default=0.05, help="the region's speed along x, nm/ps (default 0.05)")
    parser.add_argument("--ps", type=float, default=400.0, help="time the region moves, ps (default 400)")
    parser.add_argument("--interval", type=int, default=10, help="MD steps between moves (default 10)")
    parser.add_argument("--remove-buffer-net-force", action="store_true",
                        help="the buffer force without a net push (BufferForce.setRemoveNetForce)")
    parser.add_argument("--table-scale", type=float, default=1.0,
                        help="multiply the buffer-force table (default 1; 0: none, what the moving weights and "
                             "collision region do alone)")
    parser.add_argument("--lag-time", type=float, default=0.0,
                        help="ps, either sign: add the correction prototype U = τ v·F(r) (default 0: none)")
    parser.add_argument("--lag-shape", choices=("table", "switching"), default="table",
                        help="the prototype's radial shape: the table's F(r) (default) or -(integral of F) dw/dr")
    parser.add_argument("--motion-correction-time", type=float, default=0.0,
                        help="ps: the buffer force's own correction U = τ v·G, v from the region's moves (default 0)")
    parser.add_argument("--motion-correction-shape", choices=MOTION_CORRECTION_SHAPES, default="table",
                        help="its field G: the table's F (default) or 'switching', each layer's integral of F "
                             "spread along |dw/dr| (FollowAtoms(motion_correction_shape=...))")
    parser.add_argument("--config", default=None,
                        help="a sphere scene TOML with its table instead of the example's solvent")
    parser.add_argument("--out", default=None,
                        help="JSON (default: results/region_entrainment[_net_force_removed][_tableS][_lagT][_motionT].json)")
    args = parser.parse_args()
    if not args.speed > 0:
        raise SystemExit(f"--speed: must be > 0 nm/ps, got {args.speed}")
    if not np.isfinite(args.lag_time):
        raise SystemExit(f"--lag-time: must be a finite number of ps, got {args.lag_time}")
    if not args.table_scale >= 0:
        raise SystemExit(f"--table-scale: must be >= 0, got {args.table_scale}")
    try:  # the rule FollowAtoms declares for the time (the run sets the force's time directly)
        openmm_mpc.FollowAtoms((0,), motion_correction_time=args.motion_correction_time)
    except ValueError as error:
        raise SystemExit(f"--motion-correction-time: {str(error).split(': ', 1)[-1]}")
    suffix = ("_net_force_removed" if args.remove_buffer_net_force else "") + (
        "" if args.table_scale == 1.0 else f"_table{args.table_scale:g}") + (
        f"_lag{args.lag_time:g}" if args.lag_time else "") + (
        f"_{args.lag_shape}" if args.lag_time and args.lag_shape != "table" else "") + (
        f"_motion{args.motion_correction_time:g}" if args.motion_correction_time else "") + (
        f"_{args.motion_correction_shape}" if args.motion_correction_time and args.motion_correction_shape != "table"
        else "")
    out = args.out or os.path.join(HERE, "results", f"region_entrainment{suffix}.json")
    prepare_outputs(args, out)
    runs = []
    for seed in args.seeds:
        (forward, density_forward, wall_forward), (backward, density_backward, wall_backward) = (
            run(seed, sign * args.speed, args.ps, args.interval, args.remove_buffer_net_force, args.table_scale,
                args.config, args.lag_time, args.motion_correction_time, args.lag_shape, args.motion_correction_shape)
            for sign in (1, -1))
        runs.append({"seed": seed, "forward_nm_per_ps": forward.tolist(), "backward_nm_per_ps": backward.tolist(),
                     "kappa": ((forward - backward) / (2 * args.speed)).tolist(),
                     # the core's excess density (both directions); the shell's asymmetry towards the motion
                     "core_density_excess": float((density_forward[0] + density_backward[0]) / 2),
                     "shell_asymmetry_along_motion": float((density_forward[1] - density_backward[1]) / 2),
                     "wall_seconds": wall_forward + wall_backward})
        print(f"seed {seed}: kappa core/shell/outside = {runs[-1]['kappa']}, core density excess "
              f"{runs[-1]['core_density_excess']:+.4f}, shell asymmetry {runs[-1]['shell_asymmetry_along_motion']:+.4f}",
              file=sys.stderr)
    kappa = np.array([entry["kappa"] for entry in runs])
    error = kappa.std(0, ddof=1) / np.sqrt(len(runs)) if len(runs) > 1 else np.full(3, np.nan)
    result = {"speed_nm_per_ps": args.speed, "ps": args.ps, "interval": args.interval,
              "remove_buffer_net_force": args.remove_buffer_net_force, "table_scale": args.table_scale,
              "lag_time_ps": args.lag_time, "lag_shape": args.lag_shape,
              "motion_correction_time_ps": args.motion_correction_time,
              "motion_correction_shape": args.motion_correction_shape,
              "config": args.config, "zones": ["core", "shell", "outside"],
              "kappa": kappa.mean(0).tolist(), "kappa_error": error.tolist(),
              **{key: float(np.mean([entry[key] for entry in runs])) for key in
                 ("core_density_excess", "shell_asymmetry_along_motion")},
              **{key + "_error": float(np.std([entry[key] for entry in runs], ddof=1) / np.sqrt(len(runs)))
                 if len(runs) > 1 else None for key in ("core_density_excess", "shell_asymmetry_along_motion")},
              "runs": runs}
    with replacing(out), open(out, "w") as stream:
        json.dump(result, stream, indent=1)
    print(json.dumps({key: value for key, value in result.items() if key != "runs"}, indent=1))


if __name__ == "__main__":
    main()
