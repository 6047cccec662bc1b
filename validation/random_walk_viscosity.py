"""ν of a pure-identity fluid by periodic forcing: what the every-step cell thermostat does to the viscosity.

The VACF-tail prediction (validation/vacf_tails.py) needs the fluid's own D and ν, and the ν that
script takes from the transverse current at k = 2π/L is poor in a large box (±25% in 14 nm). This
measures it by periodic forcing instead, in a cubic box of ``--cells`` MPC cells (default 10: 7 nm and
6,981 particles for ``--scene formula_matched``, 6.32 nm for ``--scene default``) of that scene's
fluid with every particle's w constant or random-walking, and with ``--thermostat-passes`` MBS
passes between collisions (``buffer_cells=True``):

- the scene's :class:`openmm_mpc.BodyForce` kicks v_y by A τ cos(2π x / L) at every collision
  (τ, the scene's collision interval), A chosen for an amplitude of ``--flow-fraction`` of the thermal speed at the
  guessed ``--nu-guess``;
- after ``--transient-ps`` (≥ 10 relaxation times 1/(ν k²)) the amplitude U = 2⟨v_y cos kx⟩ is
  sampled just before each kick; ν = ln(1 + A τ / U) / (k² τ)
  (:func:`~openmm_mpc.transport.campaigns.shear.kinematic_viscosity_from_forced_amplitude`), with the
  error from ``N_BLOCKS`` blocks.

    python validation/random_walk_viscosity.py --system random_walk --thermostat-passes 29 --threads 1
    (about 3 minutes per 200 ps)
    python validation/random_walk_viscosity.py --scene default --system w0.5 --thermostat-passes 2 --threads 1
    python validation/random_walk_viscosity.py --scene default --system w0.5 --thermostat-passes 0 --no-buffer-cells
"""

import json
import os
import time

import numpy as np
from openmm import unit

import openmm_mpc
from openmm_mpc import BodyForce, ConstantIdentity, PeriodicBox, RandomWalkIdentity, SlabGeometry
from openmm_mpc._units import BOLTZMANN
from openmm_mpc.run.progress import StepProgress
from openmm_mpc.transport.campaigns.shear import kinematic_viscosity_from_forced_amplitude

from _common import parser_for, prepare_outputs, replacing

SYSTEMS = {"random_walk": RandomWalkIdentity(0.1, update_interval=10), "w0": ConstantIdentity(0.0),
           "w0.1": ConstantIdentity(0.1),
           "w0.25": ConstantIdentity(0.25), "w0.5": ConstantIdentity(0.5), "w0.75": ConstantIdentity(0.75),
           "w0.9": ConstantIdentity(0.9)}
#: The scenes whose fluid is measured: the shipped default and the earlier (formula-matched) one.
SCENES = {"default": openmm_mpc.Scene.default, "formula_matched": openmm_mpc.Scene.formula_matched}
N_BLOCKS = 10


class AmplitudeProbe:
    """Reporter at every kick step (after the model's own reporters): U = 2⟨v_y cos kx⟩ and T before the kick."""

    def __init__(self, length, interval, mass):
        self.length, self.interval, self.mass = length, interval, mass
        self.k = 2.0 * np.pi / length
        self.amplitudes, self.temperatures = [], []

    def describeNextReport(self, simulation):
        return {"steps": self.interval - simulation.currentStep % self.interval, "periodic": False,
                "include": ["positions", "velocities"]}

    def report(self, simulation, state):
        x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)[:, 0]
        v = state.getVelocities(asNumpy=True).value_in_unit(unit.nanometer / unit.picosecond)
        self.amplitudes.append(2.0 * np.mean(v[:, 1] * np.cos(self.k * x)))
        # x and z only: the forced flow is along y.
        self.temperatures.append(self.mass * np.mean(v[:, 0] ** 2 + v[:, 2] ** 2) / (2 * BOLTZMANN))


def forced_scene(system, cells, passes, flow_fraction, nu_guess, seed=None, threads=None, base="formula_matched",
                 buffer_cells=True):
    """The pure-identity cube of ``cells`` cells with ``passes`` thermostat passes and the cosine body
    force, on the fluid of the scene ``base``; returns (scene, A). ``buffer_cells=False`` (with no
    passes) leaves only the colliding cells' thermostat: the fluid of the model alone."""
    scene = SCENES[base]()
    box = cells * scene.collision.cell_size
    thermostat = scene.collision.thermostat.replace(buffer_cells=buffer_cells, passes_between_collisions=passes)
    scene = scene.replace(box=PeriodicBox(box, box, box), geometry=SlabGeometry(0.0, 0.0), identity=SYSTEMS[system],
                          collision=scene.collision.replace(thermostat=thermostat))
    if seed is not None:
        scene = scene.replace(seed=seed)
    if threads is not None:
        scene = scene.replace(execution=scene.execution.replace(threads=threads))
    k = 2.0 * np.pi / box
    acceleration = flow_fraction * np.sqrt(scene.kT / scene.lennard_jones.mass) * nu_guess * k**2
    return scene.replace(body_force=BodyForce(acceleration, "cosine")), acceleration


def measure(args):
    scene, acceleration = forced_scene(args.system, args.cells, args.thermostat_passes, args.flow_fraction,
                                       args.nu_guess, args.seed, args.threads, args.scene, not args.no_buffer_cells)
    box = scene.box.x
    interval = scene.body_force.kick_interval(scene)
    tau = interval * scene.run.time_step
    k = 2.0 * np.pi / box
    model = openmm_mpc.build_model(scene)
    simulation = model.create_simulation()
    simulation.step(int(round(args.transient_ps / tau)) * interval)
    probe = AmplitudeProbe(box, interval, scene.lennard_jones.mass)
    steps = int(round(args.sample_ps / tau)) * interval
    simulation.reporters += [probe, StepProgress(steps, f"random_walk_viscosity {args.system}")]
    wall = time.perf_counter()
    simulation.step(steps)
    wall = time.perf_counter() - wall
    amplitudes = np.array(probe.amplitudes)
    blocks = np.array_split(amplitudes, N_BLOCKS)
    block_nu = np.array([kinematic_viscosity_from_forced_amplitude(block.mean(), acceleration, tau, k)
                         for block in blocks])
    nu = float(kinematic_viscosity_from_forced_amplitude(amplitudes.mean(), acceleration, tau, k))
    return {"scene": args.scene, "system": args.system, "identity": scene.identity.to_dict(), "collision": scene.collision.to_dict(),
            "box_nm": box, "cells": args.cells, "temperature_set_K": scene.state.temperature,
            "mass_density_amu_per_nm3": scene.state.number_density * scene.lennard_jones.mass, "n_particles": scene.n_particles, "seed": scene.run.seed,
            "acceleration_nm_per_ps2": float(acceleration), "kick_interval_ps": tau, "wave_number_per_nm": k,
            "transient_ps": args.transient_ps, "sampled_ps": steps * scene.run.time_step, "kicks": len(amplitudes),
            "amplitude_nm_per_ps": float(amplitudes.mean()),
            "amplitude_error": float(amplitudes.std(ddof=1) / np.sqrt(len(amplitudes))),
            "amplitude_over_thermal_speed": float(amplitudes.mean() / np.sqrt(scene.kT / scene.lennard_jones.mass)),
            "nu_nm2_per_ps": nu, "nu_error": float(block_nu.std(ddof=1) / np.sqrt(N_BLOCKS)), "n_blocks": N_BLOCKS,
            "temperature_xz_K": float(np.mean(probe.temperatures)), "wall_seconds": wall}


def main():
    parser = parser_for(__doc__)
    parser.add_argument("--system", choices=list(SYSTEMS), default="random_walk")
    parser.add_argument("--scene", choices=list(SCENES), default="formula_matched",
                        help="whose fluid: the default scene's or the earlier formula-matched one's (default)")
    parser.add_argument("--cells", type=int, default=10, help="cubic box edge in MPC cells of the scene (default 10)")
    parser.add_argument("--thermostat-passes", type=int, default=29)
    parser.add_argument("--no-buffer-cells", action="store_true",
                        help="thermostat only the colliding cells (MBSThermostat(buffer_cells=False); needs passes 0)")
    parser.add_argument("--flow-fraction", type=float, default=0.2, help="wanted U over sqrt(kT/m) at --nu-guess")
    parser.add_argument("--nu-guess", type=float, default=0.2, help="nm^2/ps; sets A only")
    parser.add_argument("--transient-ps", type=float, default=60.0)
    parser.add_argument("--sample-ps", type=float, default=200.0)
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--threads", type=int, default=None, help="threads of the CPU platform (default: OpenMM's)")
    parser.add_argument("--out", default=None, help="JSON (default: results/random_walk_viscosity_SYSTEM_passesP.json, "
                        "with _default after SYSTEM for --scene default)")
    args = parser.parse_args()
    if args.out is None:
        args.out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results",
                                f"random_walk_viscosity_{args.system}{'_default' if args.scene == 'default' else ''}"
                                f"_passes{args.thermostat_passes}{'_colliding_only' if args.no_buffer_cells else ''}.json")
    prepare_outputs(args, args.out)
    result = measure(args)
    with replacing(args.out), open(args.out, "w") as stream:
        json.dump(result, stream, indent=1)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
