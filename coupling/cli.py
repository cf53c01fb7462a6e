"""The ``wallimpact`` command line: LIGGGHTS campaigns of a granular avalanche on a rigid wall, and the shock model."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import NoReturn

from coupling.provenance import describe as describe_package

#: What ``wallimpact --help`` says the command is.
DESCRIPTION = (
    "LIGGGHTS DEM campaigns of a dry granular avalanche hitting a rigid wall, turned into depth-averaged fields "
    "and fed to a depth-averaged shock model."
)
#: What each exit status means (printed at the end of ``wallimpact --help``).
EXIT_STATUS = """exit status:
  0  success
  1  a failure at run time: a case or campaign that failed, a conversion that failed, a file that could not be written
  2  a usage or configuration error, refused before any work started: bad arguments, config, scene or folder

errors are reported on stderr in one line: 'wallimpact COMMAND: error: ...'"""


class RunFailure(Exception):
    """A failure at run time: the command exits with status 1 (a usage or configuration error exits with 2)."""


class _Version(argparse.Action):
    """``--version``: the package's version and commit, looked up only when asked for (git runs then)."""

    def __init__(self, option_strings: list[str], dest: str, help: str | None = None) -> None:
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help=help)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(describe_package())
        parser.exit()


class _HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the line breaks of descriptions and examples, and shows every option's default that is a value."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        shown = action.default not in (None, False, argparse.SUPPRESS) and action.option_strings
        return f"{text} (default: %(default)s)" if shown and "default" not in text else text


def _model(args: argparse.Namespace) -> None:
    from coupling.study.model_sweep import run

    try:
        nc, png = run(args.config, args.output)
    except OSError as err:  # the config's own problems are ConfigErrors (exit 2); this is the writing
        raise RunFailure(_one_line(err)) from None
    logging.getLogger("wallimpact").info("wrote %s and %s", nc, png)


def _deck(args: argparse.Namespace) -> None:
    from coupling.dem.deck import check_dump_volume, deck_target_problem, write_case
    from coupling.dem.scene import load_scene

    scene = load_scene(args.scene)
    try:
        check_dump_volume(scene, allow_large=args.allow_large_dumps)
    except ValueError as err:
        raise ValueError(f"{args.scene}: {err}") from None
    problem = deck_target_problem(scene, args.output)
    if problem:
        raise FileExistsError(problem)
    directory = write_case(scene, args.output, overwrite=args.force)
    logging.getLogger("wallimpact").info("wrote case %s (%s) to %s", scene.case_id(), args.scene, directory)


def _simulate(args: argparse.Namespace) -> None:
    from coupling.dem.casedir import CaseDirectory
    from coupling.dem.deck import check_dump_volume
    from coupling.dem.runner import run_case

    log = logging.getLogger("wallimpact")
    case = CaseDirectory(args.case)
    if case.is_case() and case.problem() is None:  # else the runner says what is wrong
        try:
            check_dump_volume(case.scene(), allow_large=args.allow_large_dumps)
        except ValueError as err:
            raise ValueError(f"{case / case.SCENE}: {err}") from None
    result = run_case(
        args.case,
        ranks=args.ranks,
        timeout=args.timeout,
        progress=lambda t: log.info("%s: simulated %.3f s", args.case, t),
    )
    if not result.ok:
        raise RunFailure(f"{args.case}: {result.status}: {result.reason}")


def _convert(args: argparse.Namespace) -> None:
    from coupling.dem.casedir import CaseDirectory
    from coupling.fields.convert import case_to_convert, conversion_from_dict, convert_case, write_fields

    given = {
        k: v
        for k, v in (("kernel", args.kernel), ("width", args.width), ("spacing", args.spacing), ("window", args.window))
        if v is not None
    }
    settings = conversion_from_dict(given)
    for case in args.cases:  # every folder checked before the first is converted
        case_to_convert(case)
    for case in args.cases:
        try:
            path = write_fields(convert_case(case, settings), CaseDirectory(case) / CaseDirectory.FIELDS)
        except (ValueError, OSError) as err:
            raise RunFailure(_one_line(err)) from None
        logging.getLogger("wallimpact").info("wrote %s", path)


def _run(args: argparse.Namespace) -> int:
    from mpi4py import MPI

    from coupling.campaign.config import load_campaign
    from coupling.campaign.scheduler import SharedError, abort_job, run_campaign

    comm = MPI.COMM_WORLD
    if comm.Get_rank() != 0:  # every rank loads the campaign; rank 0 alone reports it
        logging.getLogger("coupling.campaign.config").setLevel(logging.WARNING)
    try:
        campaign = load_campaign(args.campaign, output=args.output)
        _check_dump_volumes(campaign, allow_large=args.allow_large_dumps)
    except ValueError as err:  # every rank reads the same files and fails alike
        raise SharedError(str(err), speaker=comm.Get_rank() == 0) from None
    failed: list[int] = []
    try:
        run_campaign(
            campaign,
            retry_failed=args.retry_failed,
            progress_interval=args.progress,
            wait=args.wait,
            after=lambda outcomes: failed.extend(_report(campaign, outcomes)),
        )
    except (SharedError, SystemExit):
        raise
    except BaseException as err:  # on one rank only: end the whole job, so that no other rank waits for it
        abort_job(comm, err)
    return 1 if failed else 0


def _check_dump_volumes(campaign, *, allow_large: bool) -> None:
    """Refuse, naming the campaign file and the case, a campaign with a case whose dumps would be too large."""
    from coupling.dem.deck import check_dump_volume

    for case in campaign.cases:
        try:
            check_dump_volume(case.scene, allow_large=allow_large)
        except ValueError as err:
            where = ", ".join(f"{k} = {v!r}" for k, v in case.values.items()) or "the base scene"
            raise ValueError(f"{campaign.path}: case {where}: {err}") from None


def _report(campaign, outcomes: dict) -> list[int]:
    """On rank 0, under the output's lock: say how many cases failed, write the campaign file and figures."""
    from coupling.campaign.assemble import NothingToAssemble, write_campaign
    from coupling.campaign.ledger import ledger_path

    log = logging.getLogger("wallimpact")
    failed = [index for index, outcome in outcomes.items() if outcome.status != "success"]
    if failed:
        log.error("%d of %d case(s) run now failed; see %s", len(failed), len(outcomes), ledger_path(campaign))
    try:
        write_campaign(campaign)
    except NothingToAssemble as err:
        log.error("%s", err)
        failed = failed or [-1]
    return failed


def _status(args: argparse.Namespace) -> None:
    from coupling.campaign.config import load_campaign
    from coupling.campaign.status import campaign_status, format_status

    report = campaign_status(load_campaign(args.campaign, output=args.output))
    print(json.dumps(report, indent=2) if args.json else format_status(report))


def _design_from_release(args: argparse.Namespace) -> None:
    """``wallimpact design --travel ...`` or ``--scene ...``: the depth-averaged tier, then the shock model."""
    from coupling.dem.scene import load_scene
    from coupling.study.release_design import (
        design_from_release,
        load_validation,
        release_scene,
        report_lines,
        scene_on_tier,
    )

    flow_only = [_option(n) for n, default in FLOW_ONLY.items() if getattr(args, n) not in (None, default)]
    if flow_only:
        raise ValueError(f"{flow_only[0]} is an input of a design for an arriving flow, not from a release")
    if args.travel is not None and args.scene is not None:
        raise ValueError("give the release either by --scene or by --travel (with --m-tot, --slope, --width)")
    if args.mu_b is None or args.phi is None:
        raise ValueError("a design from a release needs the material: --mu-b (bed friction) and --phi")
    record = load_validation()  # before the run: a missing record is said first
    if args.scene is not None:
        names = ("m_tot", "slope", "width", "d50", "release_length", "duration")
        given = [_option(n) for n in names if getattr(args, n) is not None]
        if given or args.rho_p is not None:
            raise ValueError(f"{given[0] if given else '--rho-p'} is read from --scene; leave it out")
        scene = scene_on_tier(load_scene(args.scene), args.mu_b, args.phi)
    else:
        missing = [_option(n) for n in ("m_tot", "slope", "width") if getattr(args, n) is None]
        if missing:
            raise ValueError(f"a design from a release needs {', '.join(missing)}")
        optional = {"release_length": args.release_length, "d50": args.d50, "duration": args.duration}
        scene = release_scene(
            args.m_tot,
            args.travel,
            args.slope,
            args.width,
            args.mu_b,
            args.phi,
            **({"rho_p": args.rho_p} if args.rho_p is not None else {}),
            **{k: v for k, v in optional.items() if v is not None},
        )
    out = design_from_release(scene, record, extrapolate=args.extrapolate)
    for phrase in out["outside"]:
        print(f"wallimpact design: warning: {phrase} lies outside the validation cases", file=sys.stderr)
    if args.json:
        print(json.dumps(out, indent=2, default=lambda v: None))
        return
    print("\n".join(report_lines(out)))


def _study(args: argparse.Namespace) -> None:
    from coupling.campaign.config import load_campaign
    from coupling.campaign.process import ensemble
    from coupling.study.study_report import write_study

    given = {"--shapes": args.shapes, "--seed-fidelity": args.seed_fidelity, "--reference": args.reference}
    fidelity_only = [flag for flag, value in given.items() if value]
    if fidelity_only and not args.fidelity:
        raise ValueError(f"{', '.join(fidelity_only)} belong to --fidelity: add it")
    if args.fidelity and not args.shapes:
        raise ValueError("--fidelity analyses the shape ladder: give --shapes")
    if args.variant:
        from coupling.study.variant import write_variant

        if not (args.against and args.knob):
            raise ValueError("--variant compares with a reference campaign: give --against and --knob")
        write_variant(
            ensemble(load_campaign(args.against)), ensemble(load_campaign(args.variant)), args.knob, Path(args.output)
        )
        return
    if not (args.ladder or args.slopes or args.check or args.runout or args.shapes):
        raise ValueError("give at least one finished campaign to analyse: --ladder, --slopes, --check or --runout")
    ladder = ensemble(load_campaign(args.ladder, output=args.ladder_output)) if args.ladder else None
    slopes = ensemble(load_campaign(args.slopes, output=args.slopes_output)) if args.slopes else None
    check = ensemble(load_campaign(args.check)) if args.check else None
    runout = ensemble(load_campaign(args.runout)) if args.runout else None
    if args.fidelity:
        from coupling.study.fidelity_report import write_fidelity

        shapes = ensemble(load_campaign(args.shapes))
        seed = ensemble(load_campaign(args.seed_fidelity)) if args.seed_fidelity else None
        reference = ensemble(load_campaign(args.reference)) if args.reference else None
        write_fidelity(shapes, Path(args.output), seed=seed, reference=reference, study=slopes, ladder=ladder)
        return
    if args.design:
        from coupling.study.runout import write_runout

        write_runout(runout, slopes, Path(args.output))
        return
    if args.feeding:
        from coupling.study.feeding import write_feeding

        if slopes is None:
            raise ValueError("--feeding analyses the slope campaign: give --slopes")
        write_feeding(slopes, Path(args.output))
        return
    if args.assumptions:
        from coupling.study.assumptions import write_assumptions

        if slopes is None:
            raise ValueError("--assumptions analyses the slope campaign: give --slopes")
        write_assumptions(slopes, Path(args.output))
        return
    write_study(ladder, slopes, Path(args.output), check)


def _band(args: argparse.Namespace) -> None:
    from coupling.analysis.statistics import check_sobol_base
    from coupling.campaign.config import load_campaign
    from coupling.campaign.process import ensemble
    from coupling.study.band_report import write_band

    check_sobol_base(args.base, "--base")  # before the campaign is loaded
    written = write_band(ensemble(load_campaign(args.campaign, output=args.results)), Path(args.output), args.base)
    logging.getLogger("wallimpact").info("wrote %d files to %s", len(written), args.output)


#: Options of ``wallimpact design`` for an arriving flow only, with their defaults (a release's are measured).
FLOW_ONLY = {"h": None, "u": None, "phi_dz": 0.6, "mu_dz": 0.4, "c_dz": 0.5, "coefficients": None}
#: Options of ``wallimpact design`` from a release only.
RELEASE_ONLY = ("travel", "mu_b", "release_length", "duration", "scene")


def _option(name: str) -> str:
    return "--" + name.replace("_", "-")


def _design(args: argparse.Namespace) -> None:
    from coupling.study.design import CASE_RANGES, check_design_inputs, design_forces, load_coefficients, recommend

    if args.travel is not None or args.scene is not None:
        return _design_from_release(args)
    given_release = [_option(n) for n in RELEASE_ONLY if getattr(args, n) is not None]
    if given_release:
        raise ValueError(f"{given_release[0]} is an input of a design from a release: give --travel or --scene too")
    missing = [_option(n) for n in ("h", "u", "phi", "slope", "width") if getattr(args, n) is None]
    if missing:
        raise ValueError(
            f"give the arriving flow ({', '.join(missing)} missing), or a release (--travel or --scene, with --mu-b)"
        )
    for name, default in FLOW_ONLY.items():
        if getattr(args, name) is None:
            setattr(args, name, default)
    if args.rho_p is None:
        from coupling.dem.scene import Particles

        args.rho_p = Particles.density
    given = {"h": args.h, "u": args.u, "phi": args.phi, "slope": args.slope, "width": args.width}
    given |= {"m_tot": args.m_tot, "d50": args.d50, "rho_p": args.rho_p, "phi_dz": args.phi_dz}
    given |= {"mu_dz": args.mu_dz, "c_dz": args.c_dz}
    check_design_inputs(given)
    fit = load_coefficients(args.coefficients)
    out = design_forces(**given, fit=fit, extrapolate=args.extrapolate)
    best = recommend(out, fit)
    flags = {"h/d50": "--d50", "released mass": "--m-tot"}
    warnings = [f"{phrase} lies outside the DEM cases behind the coefficients" for phrase in out["outside"]]
    warnings += [f"{name} not checked against the DEM cases (give {flags[name]})" for name in out["unchecked"]]
    for warning in warnings:
        print(f"wallimpact design: warning: {warning}", file=sys.stderr)
    if args.json:
        forces = {k: (None if isinstance(v, float) and v != v else v) for k, v in out.items()}  # NaN: not computed
        ranges = {key: fit[key] for key in CASE_RANGES}
        report = {"recommended": best, "inputs": given, "forces": forces, "case_ranges": ranges, "warnings": warnings}
        print(json.dumps(report, indent=2))
        return
    spread = 100 * out["scatter"]
    rho = args.rho_p * args.phi
    low, high = fit["froude_range"]
    lines = [
        best["line"],
        f"arriving flow: h = {args.h:g} m, u = {args.u:g} m/s, phi = {args.phi:g}, Fr = {out['froude']:.3f}"
        f" (the DEM cases' {low:.2f}-{high:.2f}{'' if out['in_fit_range'] else '; EXTRAPOLATED'})",
        f"fitted law F = rho h w (alpha u^2 + kappa g cos h) = {rho:g} kg/m3 x {args.h:g} m x {args.width:g} m x "
        f"({fit['alpha']:.3f} x ({args.u:g} m/s)^2 + {fit['kappa']:.3f} x {out['g_cos_h']:.4g} m2/s2)"
        f" = {out['law']:.4g} N +- {spread:.0f} % (scatter of the DEM cases), that is C_d(Fr) = {out['c_d']:.3f} "
        f"+- {out['c_d_se']:.3f}, k(Fr) = {out['k']:.2f} +- {out['k_se']:.2f} (fit s.e.)",
        f"shock model (phi_dz {args.phi_dz:g}, mu_dz {args.mu_dz:g}, c_dz {args.c_dz:g}, h_plus 0): "
        f"jump force F_s = {out['jump_force']:.4g} N",
    ]
    if args.m_tot is not None:
        lines.append(
            f"shock model, {args.m_tot:g} kg arriving steadily: peak {out['model_peak']:.4g} N, "
            f"residual {out['model_residual']:.4g} N"
        )
    lines += [
        f"for comparison, hydrodynamic C_d rho u^2 h w, C_d = {fit['c_d_constant']:.3f} (mean of the DEM cases, "
        f"which scatter by {100 * fit['c_d_constant_scatter']:.0f} %): F = {out['hydrodynamic']:.4g} N",
        f"for comparison, hydrostatic k/2 rho g cos h^2 w, k = {fit['k_constant']:.2f} (mean of the DEM cases, "
        f"which scatter by {100 * fit['k_constant_scatter']:.0f} %): F = {out['hydrostatic']:.4g} N",
    ]
    print("\n".join(lines))


def _scene_keys(args: argparse.Namespace) -> None:
    from coupling.dem.scene import Scene
    from coupling.records import describe, describe_markdown

    if args.markdown:
        print(describe_markdown(Scene, "Scene keys"), end="")
        return
    rows = describe(Scene)
    width = max(len(r[0]) for r in rows)
    for name, unit, default, doc in rows:
        print(f"{name:<{width}}  {unit or '-':<8} {default:<26} {doc}")


def _allow_large_dumps(parser: argparse.ArgumentParser) -> None:
    """The flag that lifts the bound on a scene's expected dump volume (deck, simulate, run)."""
    parser.add_argument(
        "--allow-large-dumps",
        action="store_true",
        help="accept a scene whose dumps are expected above 2 GB a case (coupling.dem.deck.MAX_DUMP_BYTES)",
    )


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line (``wallimpact design: error: ... (see --help)``), exit 2."""

    def error(self, message: str) -> NoReturn:
        """Print the error in one line naming the command and where its usage is, and exit with status 2."""
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wallimpact`` with its subcommands.

    Long because it is a declaration, not logic: every command's arguments and help in one place, read top to
    bottom in the order ``wallimpact --help`` lists them.
    """
    parser = _Parser(prog="wallimpact", description=DESCRIPTION, epilog=EXIT_STATUS, formatter_class=_HelpFormatter)
    parser.add_argument("--version", action=_Version, help="print the package's version and git commit, and exit")
    parser.add_argument("-q", "--quiet", action="store_true", help="log warnings and errors only")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, summary: str, description: str, example: str) -> argparse.ArgumentParser:
        return sub.add_parser(
            name,
            help=summary,
            description=f"{summary}.\n\n{description}",
            epilog=f"example:\n  {example}\n\n{EXIT_STATUS}",
            formatter_class=_HelpFormatter,
        )

    model = command(
        "model",
        "evaluate the shock model over a slope sweep fed with a synthetic surge",
        "Writes model.nc (CF netCDF) and model.png into the output directory; no DEM is run.",
        "wallimpact model campaigns/model_slopes.toml -o results/model_slopes",
    )
    model.add_argument("config", help="TOML config, e.g. campaigns/model_slopes.toml")
    model.add_argument("-o", "--output", default="results/model_slopes", help="output directory")
    model.set_defaults(func=_model)
    deck = command(
        "deck",
        "write a LIGGGHTS case directory (deck, meshes, resolved scene) from a scene",
        "The output must be new, empty, or a case folder of the same scene (--force replaces its deck and removes\n"
        "its results); any other folder with files is refused.  'wallimpact scene-keys' lists the scene's keys.",
        "wallimpact deck campaigns/scenes/impact_small.toml -o case",
    )
    deck.add_argument("scene", help="scene TOML file")
    deck.add_argument("-o", "--output", required=True, help="case directory to write")
    deck.add_argument("--force", action="store_true", help="replace the deck of an existing case directory")
    _allow_large_dumps(deck)
    deck.set_defaults(func=_deck)
    simulate = command(
        "simulate",
        "run a case directory with LIGGGHTS",
        "Writes the run's log, dumps, wall force and run.json into the case directory.",
        "wallimpact simulate case -n 2 --timeout 600",
    )
    simulate.add_argument("case", help="case directory written by 'wallimpact deck'")
    simulate.add_argument("-n", "--ranks", type=int, default=1, help="MPI ranks (mpirun is used for more than 1)")
    simulate.add_argument("--timeout", type=float, default=None, help="seconds before the run is killed")
    _allow_large_dumps(simulate)
    simulate.set_defaults(func=_simulate)
    convert = command(
        "convert",
        "turn finished case directories into fields.nc (depth-averaged fields)",
        "Every folder is checked to be a case directory before the first is converted.",
        "wallimpact convert case --kernel lucy --width 2",
    )
    convert.add_argument("cases", nargs="+", help="case directories")
    convert.add_argument(
        "--kernel", choices=("heaviside", "lucy", "gaussian"), help="coarse-graining kernel (default: lucy)"
    )
    convert.add_argument("--width", type=float, help="kernel width in d50 (default: 2.0)")
    convert.add_argument("--spacing", type=float, help="grid cell length in d50 (default: 0.5)")
    convert.add_argument("--window", type=float, help="incoming-flow window in d50 (default: 15.0)")
    convert.set_defaults(func=_convert)
    run = command(
        "run",
        "run a campaign (under mpirun: cases side by side on the ranks)",
        "Runs the cases not finished yet, then writes campaign.nc (CF netCDF) and its figures; exits 1 if a case\n"
        "failed (the ledger, ledger.jsonl, says why).",
        "mpirun -np 2 wallimpact run campaigns/smoke.toml -o results/smoke",
    )
    run.add_argument("campaign", help="campaign TOML, e.g. campaigns/smoke.toml")
    run.add_argument("-o", "--output", help="results directory (default: the campaign's campaign.output)")
    run.add_argument("--retry-failed", action="store_true", help="run again the cases recorded as failed")
    run.add_argument("--progress", type=float, default=10.0, help="seconds between progress lines")
    run.add_argument("--wait", action="store_true", help="wait for another run of the same output to end")
    _allow_large_dumps(run)
    run.set_defaults(func=_run)
    status = command(
        "status",
        "a campaign's state without running it: each case finished, failed, stale or queued, its cost so far and left",
        "The state of every case of a campaign (finished; failed, with the reason; stale, with why; queued), the\n"
        "ledger's measured cost so far and the estimated core-seconds left.  Runs nothing, writes nothing, takes no\n"
        "lock: it may be asked while the campaign runs.",
        "wallimpact status campaigns/smoke.toml -o results/smoke --json",
    )
    status.add_argument("campaign", help="campaign TOML, e.g. campaigns/smoke.toml")
    status.add_argument("-o", "--output", help="results directory (default: campaign.output)")
    status.add_argument("--json", action="store_true", help="print the state as JSON (for scripts)")
    status.set_defaults(func=_status)
    study = command(
        "study",
        "analyse finished ladder and slope campaigns: figures, tables, study.md",
        "Reads finished campaigns only (run them first with 'wallimpact run'); --feeding, --assumptions, --fidelity\n"
        "and --design each write one analysis instead of the study.",
        "wallimpact study --ladder campaigns/ladder.toml --slopes campaigns/slopes.toml -o results/study",
    )
    study.add_argument("--ladder", help="the accuracy-ladder campaign TOML (finished)")
    study.add_argument("--ladder-output", help="its results directory (default: its campaign.output)")
    study.add_argument("--slopes", help="the slope campaign TOML (finished)")
    study.add_argument(
        "--variant",
        help="a finished campaign that changes one scene key (--knob) of finished settings of --against: <name>.md, "
        "each measure's difference with its 95 %% interval over packings",
    )
    study.add_argument("--against", help="the reference campaign TOML of --variant (finished)")
    study.add_argument("--knob", help="the dotted scene key --variant changes, e.g. release.gate")
    study.add_argument("--slopes-output", help="its results directory (default: its campaign.output)")
    study.add_argument("--check", help="a finished campaign of the combined setting against the finest (ladder_check)")
    study.add_argument(
        "--feeding",
        action="store_true",
        help="only the comparison of how the model is fed and scored (window anchors, common time base, bore "
        "speed): feeding.md and feeding.png",
    )
    study.add_argument(
        "--assumptions",
        action="store_true",
        help="only the model fed with the measured beta1, k1, k2 and jump length, and the share of the peak gap "
        "each closes: assumptions.md and assumptions.png",
    )
    study.add_argument("--shapes", help="the shape ladder campaign TOML (finished), for --fidelity")
    study.add_argument("--seed-fidelity", help="the seed-fidelity campaign TOML (finished), for --fidelity")
    study.add_argument(
        "--reference", help="Hertz spheres on the seed-fidelity scene and slopes (finished), for --fidelity"
    )
    study.add_argument(
        "--fidelity",
        action="store_true",
        help="only the particle-shape and contact-law rungs of --shapes (with the cases of --seed-fidelity at its "
        "slope), the accuracy-cost figure with them beside the knobs of --ladder, and the seed's claims on "
        "--seed-fidelity against --reference (and --slopes beside): fidelity.md, fidelity_rows.md, "
        "fidelity_claims.md, ladder_error_cost.png",
    )
    study.add_argument("--runout", help="the run-out campaign TOML (finished), for --design")
    study.add_argument(
        "--design",
        action="store_true",
        help="only the run-out sweep (runout.md) and the design coefficients of every case of --runout and --slopes: "
        "design.md, design.png, design_coefficients.json",
    )
    study.add_argument("-o", "--output", default="results/study", help="where the study is written")
    study.set_defaults(func=_study)
    band = command(
        "band",
        "the shock model's band (5th-95th percentiles) from its input uncertainty against a finished campaign's DEM, "
        "with Sobol indices",
        "Per slope: the model's inputs drawn from their packing distributions (phi_dz, mu_dz, c_dz, h_plus, the\n"
        "window over 10-20 d50 at both anchors, k1 and k2 as measured), the model run on every draw, its 90 % band\n"
        "against the DEM, the share of the DEM's rise and plateau inside it, first- and total-order Sobol indices\n"
        "of its peak and residual (docs/study/band.md): band.md, inside.md, sobol.md (each with .json), band.nc\n"
        "and band_slope_<slope>.png.",
        "wallimpact band campaigns/slopes.toml --results ../results/slopes -o results/band",
    )
    band.add_argument("campaign", help="the campaign TOML (finished, at least 2 packings a slope)")
    band.add_argument("--results", help="its results directory (default: its campaign.output)")
    band.add_argument("--base", type=int, default=4096, help="Saltelli base points a slope (a power of 2)")
    band.add_argument("-o", "--output", default="results/band", help="where the band is written")
    band.set_defaults(func=_band)
    design = command(
        "design",
        "the design force of a wall for an arriving flow: the recommendation first, then the fitted law, the shock "
        "model and the hydrostatic and hydrodynamic formulas with the project's coefficients",
        "The recommended design force of a wall for an arriving flow, and its basis: the larger of the fitted law\n"
        "plus its scatter band and the shock model's peak (docs/design.md).  A flow outside the DEM cases behind\n"
        "the coefficients (Froude number, h, h/d50, released mass, width) is refused unless --extrapolate.\n"
        "From a release (--travel or --scene) the depth-averaged tier runs in seconds, the shock model is fed with\n"
        "its arriving flow, and the design force is the larger of the two predictions, each corrected by its worst\n"
        "error on the validation cases nearest the input (printed with them); a release outside the validation\n"
        "cases (slope, travel, released mass, width) is refused unless --extrapolate.",
        "wallimpact design --h 0.1 --u 3 --phi 0.5 --slope 40 --width 0.2 --m-tot 40 --d50 0.01875\n"
        "  wallimpact design --m-tot 40 --travel 1.2 --slope 40 --width 0.2 --mu-b 0.33 --phi 0.22",
    )
    for flag, text in (
        ("--h", "thickness of the arriving flow normal to the bed, m"),
        ("--u", "its speed along the bed, m/s"),
        ("--phi", "its solid volume fraction (from a release: the material's, the depth-averaged tier's)"),
        ("--slope", "slope, degrees"),
        ("--width", "wall width, m"),
    ):
        design.add_argument(flag, type=float, help=text)
    design.add_argument("--m-tot", type=float, help="released mass, kg (for the model's peak and residual)")
    design.add_argument("--d50", type=float, help="median grain diameter, m (to check h/d50 against the DEM cases)")
    design.add_argument("--rho-p", type=float, help="particle density, kg/m3 (default: a scene's, 2500)")
    design.add_argument("--phi-dz", type=float, help="dead-zone volume fraction (default 0.6)")
    design.add_argument("--mu-dz", type=float, help="dead-zone bed friction coefficient (default 0.4)")
    design.add_argument("--c-dz", type=float, help="dead-zone shape coefficient (default 0.5)")
    release = design.add_argument_group(
        "from a release (docs/depth_averaged.md): the depth-averaged tier gives the arriving flow, the shock model "
        "the force; with --m-tot, --slope, --width, --phi, --mu-b (and --d50, --rho-p)"
    )
    release.add_argument("--travel", type=float, help="distance from the release box's front to the wall, m")
    release.add_argument("--mu-b", type=float, help="the material's bed friction coefficient")
    release.add_argument("--release-length", type=float, help="release box length along the chute, m (default 0.8)")
    release.add_argument("--duration", type=float, help="simulated time, s (default 2)")
    release.add_argument(
        "--scene", help="a scene TOML whose release (box, chute, slope, width, grains) the design is for"
    )
    design.add_argument("--coefficients", help="a design fit (design_coefficients.json; default: the package's)")
    design.add_argument(
        "--extrapolate",
        action="store_true",
        help="allow a flow outside the DEM cases behind the coefficients (Froude number, h, h/d50, released mass, "
        "width), or a release outside the validation cases (slope, travel, released mass, width): warned of "
        "instead of refused",
    )
    design.add_argument("--json", action="store_true", help="print the recommendation and every force as JSON")
    design.set_defaults(func=_design)
    keys = command(
        "scene-keys",
        "list every scene key with its unit, default and meaning",
        "The keys a scene TOML may set, as dotted names ([geometry] slope_deg is geometry.slope_deg).",
        "wallimpact scene-keys",
    )
    keys.add_argument("--markdown", action="store_true", help="print the keys as a markdown table (docs/scene-keys.md)")
    keys.set_defaults(func=_scene_keys)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``wallimpact`` console script."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO, format="%(name)s: %(message)s")
    try:
        return args.func(args) or 0
    except RunFailure as err:
        print(f"wallimpact {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return 1
    except (ValueError, OSError, RuntimeError) as err:
        if getattr(err, "speaker", True):  # an error every MPI rank raises alike is reported once
            print(f"wallimpact {args.command}: error: {_one_line(err)}", file=sys.stderr)
        return getattr(err, "exit_status", 2)  # 1: a case's products are not whole (IncompleteDumpError)


def _one_line(err: BaseException) -> str:
    """The message of an error on one line (an OSError names its file)."""
    if isinstance(err, OSError) and err.filename is not None and str(err.filename) not in str(err.strerror):
        text = f"{err.filename}: {err.strerror or err}"
    else:
        text = str(err)
    return " ".join(text.split())


if __name__ == "__main__":
    sys.exit(main())
