"""Command line of openmm-mpc.

``python -m openmm_mpc run`` runs a scene (the built-in default unless --config);
``match`` prints MPC parameters matched to the LJ fluid's D and η; ``transport`` measures them.
"""
# This module only parses arguments (the docstring above is the --help text); what each command
# does is in openmm_mpc.run.

import argparse
import sys
import traceback

import openmm

from openmm_mpc import __version__
from openmm_mpc.backends import native
from openmm_mpc.run import progress
from openmm_mpc.run.equilibrate import NotConverged, equilibrate_buffer_force
from openmm_mpc.run.guard import InstabilityError
from openmm_mpc.run.match import match_scene
from openmm_mpc.run.preflight import check_output_directory, check_output_file, check_platform
from openmm_mpc.run.transport import measure_scene_transport
from openmm_mpc.run.workflow import RunInterrupted, load_scene, resumed_scene_file, run_scene
from openmm_mpc.scene.scene import BACKENDS, PLATFORMS
from openmm_mpc.transport.campaigns.measure import FLUIDS
from openmm_mpc.transport.matching import SEED_DIFFUSION, SEED_VISCOSITY_PA_S


#: Exit codes: done; bad input (one line naming the parameter; argparse's own too); the run went
#: unstable; equilibrate did not converge. A run stopped by a signal exits 130 (SIGINT) or 143 (SIGTERM).
EXIT_OK, EXIT_USAGE, EXIT_UNSTABLE, EXIT_NOT_CONVERGED = 0, 2, 3, 4


def _parser():
    parser = argparse.ArgumentParser(prog="python -m openmm_mpc", description=__doc__)
    parser.add_argument("--version", action="version", version=f"openmm-mpc {__version__}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", help="on an error, print the traceback too")
    common.add_argument("--quiet", action="store_true", help="no progress lines (they are only shown on a terminal)")
    commands = parser.add_subparsers(dest="command", required=True)
    add = lambda name, help: commands.add_parser(name, help=help, parents=[common])  # noqa: E731
    run = add("run", "run a scene and write its outputs")
    run.add_argument("--config", help="scene TOML file (default: the built-in default scene with its shipped "
                                      "buffer-force table)")
    run.add_argument("--no-buffer-force", action="store_true",
                     help="run without a buffer-force table (the default's or the config's), to see what it fixes")
    run.add_argument("--steps", type=int, help="MD steps (default: the scene's run.steps)")
    run.add_argument("--out", default="runs/default", help="output directory (default: runs/default)")
    run.add_argument("--backend", choices=BACKENDS, help="force backend (default: the scene's execution.backend)")
    run.add_argument("--platform", choices=PLATFORMS, help="OpenMM platform (default: the scene's execution.platform)")
    run.add_argument("--seed", type=int, help="random seed (default: the scene's run.seed)")
    run.add_argument("--report-interval", type=int, help="steps between frames and profile samples")
    run.add_argument("--threads", type=int, help="CPU platform threads, >= 1 (default: OpenMM's choice)")
    run.add_argument("--checkpoint-every", type=int, metavar="N",
                     help="write a checkpoint into --out every N steps (N >= 0; 0 or absent: only at the end)")
    run.add_argument("--overwrite", action="store_true",
                     help="a new run into an --out holding another run's files removes them first (default: refused)")
    run.add_argument("--resume", metavar="DIR", help="continue the run in DIR (its scene.toml and checkpoint) up to "
                                                    "--steps in total, writing the same outputs there")

    match = add("match", "MPC parameters whose analytic (or, with --measured, measured) D and eta equal the LJ "
                         "fluid's (exit 4 if the measured ones miss --measured-tolerance)")
    match.add_argument("--config", help="scene TOML giving density, temperature, mass, time step and box "
                                        "(default: the built-in default scene)")
    match.add_argument("--target-D", type=float, default=SEED_DIFFUSION, help="target D, nm^2/ps (default 0.0056)")
    match.add_argument("--target-eta", type=float, default=SEED_VISCOSITY_PA_S, help="target eta, Pa s (default 1.74e-4)")
    match.add_argument("--min-particles-per-cell", type=float, default=None,
                       help="fewest mean particles per cell M (default 5; 3 with --measured); at most 20")
    match.add_argument("--tolerance", type=float, default=0.02, help="largest relative miss of D or eta (default 0.02)")
    match.add_argument("--free-cell-size", action="store_true",
                       help="do not require the cell size to divide the scene's box (the written scene's box is "
                            "then rounded to whole cells)")
    match.add_argument("--measured", action="store_true",
                       help="match the measured D and eta: search with the model of the measured D (kinetic + "
                            "kT/(6 pi eta c a)), confirm by pure-MPC runs (eta by periodic forcing, D by Green-Kubo "
                            "+ Yeh-Hummer), correct the model from each run; at most 3 runs, each 2-3 minutes on one thread")
    match.add_argument("--measured-tolerance", type=float, default=0.03,
                       help="accepted relative miss of the measured D and of the measured eta (default 0.03)")
    match.add_argument("--json", action="store_true", help="print one JSON object")
    match.add_argument("--write-scene", metavar="FILE.toml", help="write the scene with the matched MPC parameters")

    equilibrate = add("equilibrate", "iterate the buffer force to a flat density and save it (exit 4 if it does "
                                     "not converge)")
    equilibrate.add_argument("--config", help="scene TOML (default: the built-in default scene)")
    equilibrate.add_argument("--out", default="runs/equilibrate", help="output directory (default: runs/equilibrate)")
    equilibrate.add_argument("--iterations", type=int, default=30, help="most iterations, >= 1 (default 30)")
    equilibrate.add_argument("--equilibration-steps", type=int, default=500, help="steps after each update (default 500)")
    equilibrate.add_argument("--sampling-steps", type=int, default=6000, help="steps sampled per iteration, >= 20 (default 6000)")
    equilibrate.add_argument("--tolerance", type=float, default=0.02, help="flatness target, max |rho/rho0 - 1|")
    equilibrate.add_argument("--relaxation", type=float, default=1.0,
                             help="under-relaxation factor in (0, 1] (default 1: the ideal-gas compressibility "
                                  "already under-estimates the LJ liquid's stiffness)")
    equilibrate.add_argument("--smoothing", type=float, default=0.2,
                             help="Gaussian smoothing of the density before differentiating, nm (default 0.2)")
    equilibrate.add_argument("--edge-taper", type=float, default=0.2,
                             help="each update ramps to zero over this distance from the buffer edges, nm (default 0.2)")
    equilibrate.add_argument("--compressibility", type=float,
                             help="kappa_T of the fluid, nm^3 mol/kJ (default: the ideal gas's 1/(n kT))")
    equilibrate.add_argument("--bin-width", type=float,
                             help="width of the profile's bins, nm (default: the scene's, about sigma/2; sigma/8 "
                                  "resolves a density alternation of period sigma)")
    equilibrate.add_argument("--long-wavelength-compressibility", type=float,
                             help="kappa_L, nm^3 mol/kJ: the gain of the profile smoothed over --long-wavelength "
                                  "(default: the same gain as the rest)")
    equilibrate.add_argument("--long-wavelength", type=float, default=0.3,
                             help="smoothing of the long-wavelength part, nm (default 0.3)")
    equilibrate.add_argument("--taper", choices=("force", "potential"), default="force",
                             help="what the edge taper multiplies: the force of each update (default) or its "
                                  "potential (also corrects a uniform deficit across a buffer)")
    equilibrate.add_argument("--atomistic-density-correction", action="store_true",
                             help="also correct the atomistic region's mean density, by a potential step spread "
                                  "over the buffer as w (which the tapered update cannot reach)")
    equilibrate.add_argument("--backend", choices=BACKENDS)
    equilibrate.add_argument("--seed", type=int)

    transport = add("transport", "measure D and eta of a scene's fluid by simulation")
    transport.add_argument("--config", help="scene TOML (default: the built-in default scene)")
    transport.add_argument("--fluid", choices=FLUIDS, default="mpc", help="which fluid to measure (default mpc)")
    transport.add_argument("--frames", type=int, default=3000, help="frames sampled, >= 10 per block (default 3000)")
    transport.add_argument("--frame-interval", type=int,
                           help="MD steps between frames (default: the collision interval for mpc, where the VACF's "
                                "trapezoid is exact; 20 otherwise)")
    transport.add_argument("--equilibration", type=int, default=1000, help="MD steps before sampling")
    transport.add_argument("--max-lag", type=float, help="Green-Kubo integration limit, ps (default: a fifth of a block)")
    transport.add_argument("--blocks", type=int, default=5)
    transport.add_argument("--forcing-collisions", type=int, default=2000,
                           help="MPC: collisions of the periodic-forcing measurement of eta in a cubic box of 10 "
                                "cells (default 2000; 0 skips it)")
    transport.add_argument("--backend", choices=BACKENDS)
    transport.add_argument("--out", help="write the result JSON here")
    transport.add_argument("--beside", metavar="RESULT.json",
                           help="an earlier transport result (the other fluid, say): print its measured D and eta in "
                                "a table beside this run's")
    return parser


def _with_overrides(scene, **values):
    """``scene`` with the options given on the command line (None: not given) replacing its own."""
    changes = {key: value for key, value in values.items() if value is not None}
    return scene.replace(**changes) if changes else scene


def run(args):
    if args.resume:
        if args.config:
            raise ValueError("resume: --config cannot be combined with --resume (the run's own scene.toml is used)")
        args.config, args.out = resumed_scene_file(args.resume), args.resume
    scene = load_scene(args.config, with_buffer_force=True)
    if args.no_buffer_force:
        scene = scene.replace(buffer_force_table=None)
    scene = _with_overrides(scene, steps=args.steps, seed=args.seed, backend=args.backend, platform=args.platform,
                            report_interval=args.report_interval, threads=args.threads)
    check_output_directory(args.out, "out")
    check_platform(scene.execution.platform)
    return run_scene(scene, args.out, checkpoint_every=args.checkpoint_every, resume=bool(args.resume),
                     overwrite=args.overwrite)


def match(args):
    return match_scene(load_scene(args.config), args.target_D, args.target_eta, as_json=args.json,
                       write_scene=args.write_scene, min_particles_per_cell=args.min_particles_per_cell,
                       tolerance=args.tolerance, free_cell_size=args.free_cell_size, measured=args.measured,
                       measured_tolerance=args.measured_tolerance)


def equilibrate(args):
    scene = _with_overrides(load_scene(args.config), backend=args.backend, seed=args.seed)
    check_output_directory(args.out, "out")
    check_platform(scene.execution.platform)
    return equilibrate_buffer_force(scene, args.out, iterations=args.iterations,
                                    equilibration_steps=args.equilibration_steps, sampling_steps=args.sampling_steps,
                                    tolerance=args.tolerance, relaxation=args.relaxation, smoothing=args.smoothing,
                                    edge_taper=args.edge_taper, compressibility=args.compressibility,
                                    bin_width=args.bin_width, taper=args.taper,
                                    long_wavelength_compressibility=args.long_wavelength_compressibility,
                                    long_wavelength=args.long_wavelength,
                                    atomistic_density_correction=args.atomistic_density_correction)


def transport(args):
    scene = _with_overrides(load_scene(args.config), backend=args.backend)
    if args.out:
        check_output_file(args.out, "out")
    check_platform(scene.execution.platform)
    return measure_scene_transport(scene, args.fluid, frames=args.frames, frame_interval=args.frame_interval,
                                   equilibration=args.equilibration, max_lag_ps=args.max_lag, n_blocks=args.blocks,
                                   forcing_collisions=args.forcing_collisions, out=args.out, beside=args.beside)


COMMANDS = {"run": run, "match": match, "equilibrate": equilibrate, "transport": transport}


def _one_line(error):
    """The message of ``error`` on one line (a user error is one line, whatever raised it)."""
    text = " ".join(str(error).split()) or type(error).__name__
    if isinstance(error, OSError) and error.filename and str(error.filename) not in text:
        text += f": {error.filename}"
    return text


def _fail(args, prefix, error, code):
    if getattr(args, "debug", False):
        traceback.print_exception(error, file=sys.stderr)
    print(f"openmm-mpc: {prefix}{_one_line(error)}", file=sys.stderr)
    return code


def main(argv=None):
    """Run the command of ``argv`` (default: sys.argv[1:]); returns the exit code.

    0: done; 2: bad input, a missing or unwritable file, an unavailable platform (one line naming
    the parameter and what is allowed; argparse also exits with 2 on a bad flag); 3: the run went
    unstable; 4: ``equilibrate`` did not converge; 130/143: the run stopped on SIGINT/SIGTERM
    (after writing its summary, final state and checkpoint). ``--debug`` adds the traceback.
    """
    args = _parser().parse_args(argv)
    progress.set_quiet(args.quiet)
    if getattr(args, "backend", None) != "reference":
        warning = native.take_fallback_warning()  # the reason the run will be slow: the first line it prints
        if warning:
            print(f"openmm-mpc: warning: {warning}", file=sys.stderr, flush=True)
    try:
        COMMANDS[args.command](args)
    except RunInterrupted as error:
        return _fail(args, "", error, error.exit_code)
    except InstabilityError as error:
        return _fail(args, "run stopped: ", error, EXIT_UNSTABLE)
    except NotConverged as error:
        return _fail(args, "error: ", error, EXIT_NOT_CONVERGED)
    except (ValueError, TypeError, OSError, openmm.OpenMMException) as error:
        return _fail(args, "error: ", error, EXIT_USAGE)
    return EXIT_OK
