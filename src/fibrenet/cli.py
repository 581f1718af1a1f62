"""The ``fibrenet`` command line (also ``python -m fibrenet``).

Every failure is one line on stderr (``fibrenet <command>: <kind>: <what>``)
and an exit status that tells its kind (see `EXIT_CODES`); ``--verbose``
adds the traceback.
"""

from __future__ import annotations

import argparse
import logging
import sys

from . import __version__

#: exit status of each kind of failure (also in ``fibrenet --help``)
EXIT_CODES = {
    0: "success",
    1: "internal error (a bug: please report it with the output of --verbose)",
    2: "bad input: arguments, configuration or input files (nothing was written)",
    3: "numerical failure: a step diverged or a solve failed (the state before it is "
       "kept in the checkpoint)",
    4: "output error: a file could not be written (disk full, permissions); "
       "existing files are intact",
    130: "interrupted by SIGINT (checkpoint written; rerun to continue)",
    143: "terminated by SIGTERM (checkpoint written; rerun to continue)",
}


def _bench(args) -> int:
    from .bench import run

    run(n_tangents=args.n_tangent, n_fibres=args.fibres, threads=args.threads,
        finite_part=not args.local_only, n_steps=args.steps)
    return 0


#: options that act only with another setting, per command: (their
#: destinations, that setting, whether it is on). Given without it they
#: would be ignored, so they are refused (exit status 2, nothing written).
_SWITCHES = {
    "shear": (
        (("steric_eps0", "steric_delta", "steric_scheme", "steric_linearise"), "--sterics",
         lambda a: a.sterics),
        (("relax_ramp", "relax_dt"), "a --relax-time above 0", lambda a: a.relax_time > 0),
        (("hydro_tol", "hydro_rtol", "hydro_max_iter", "hydro_radius", "hydro_start",
          "hydro_recycle", "hydro_relax"), "--hydrodynamics", lambda a: a.hydrodynamics),
        # the coupled PCG: implicit links or implicit contacts
        (("solver_rtol",), "--link-scheme implicit or --sterics with --steric-scheme implicit",
         lambda a: a.link_scheme == "implicit" or (a.sterics and a.steric_scheme == "implicit")),
    ),
    "generate": (
        (("max_links_per_site",), "--site-model one_link_per_pair",
         lambda a: a.site_model == "one_link_per_pair"),
        (("binding_site_width", "window_rule"), "--site-model site_capacity",
         lambda a: a.site_model == "site_capacity"),
        (("steric_delta",), "a --steric-eps0 above 0", lambda a: a.steric_eps0 > 0),
    ),
}


def _check_switches(args, given) -> None:
    """Refuse options that the command line `given` sets while their switch is off."""
    for dests, switch, on in _SWITCHES.get(args.command, ()):
        named = [d for d in dests if d in given]
        if named and not on(args):
            one = len(named) == 1
            names = ", ".join("--" + d.replace("_", "-") for d in named)
            raise ValueError(f"{names} {'has' if one else 'have'} no effect without {switch}: "
                             f"add it, or leave {'it' if one else 'them'} out")


def _shear(args) -> int:
    from .runs.shear import ShearConfig, run_shear

    cfg = ShearConfig(
        bending_stiffness=args.ei, amplitude=args.amplitude, direction=args.direction,
        frequency=args.frequency, cycles=args.cycles, dt=args.dt,
        samples_per_cycle=args.samples_per_cycle, crosslink_stiffness=args.crosslink_stiffness,
        finite_part=args.mobility == "sbt", delta=args.delta, sterics=args.sterics,
        steric_eps0=args.steric_eps0, steric_delta=args.steric_delta,
        steric_scheme=args.steric_scheme, steric_linearise=args.steric_linearise,
        relax_time=args.relax_time,
        relax_ramp=args.relax_ramp, relax_dt=args.relax_dt,
        link_scheme=args.link_scheme, time_scheme=args.time_scheme, theta=args.theta,
        implicit_tension=not args.explicit_tension, solver_rtol=args.solver_rtol,
        fallback_dt=tuple(args.fallback_dt), hydrodynamics=args.hydrodynamics,
        hydro_tol=args.hydro_tol, hydro_rtol=args.hydro_rtol,
        hydro_max_iter=args.hydro_max_iter, hydro_radius=args.hydro_radius,
        hydro_start=args.hydro_start, hydro_recycle=args.hydro_recycle,
        hydro_relax=args.hydro_relax, substeps_on_stop=args.substeps_on_stop)
    run_shear(args.network, args.out, cfg, checkpoint_path=args.checkpoint,
              checkpoint_interval=args.checkpoint_interval,
              stop_after_steps=args.stop_after_steps,
              labels={"variant": args.variant} if args.variant else None,
              force_resume=args.force_resume)
    return 0


def _random_network(args) -> int:
    from .io import prepare_output
    from .networks.random import random_network
    from .provenance import provenance

    prepare_output(args.out)

    net = random_network(args.n_fibres, box=args.box, n_tangent=args.n_tangent,
                         n_uniform=args.n_uniform, radius=args.radius,
                         link_cutoff=args.link_cutoff,
                         rest_length=("initial" if args.rest_length is None else args.rest_length),
                         seed=args.seed)
    net.attrs.update(provenance(config=vars(args) | {"func": None}, seed=args.seed))
    net.save(args.out)
    return 0


def _collect(args) -> int:
    from .analysis.collect import collect_runs
    from .io import atomic_write_dataset, prepare_output

    prepare_output(args.out, inputs=[("run", r) for r in args.runs]
                   + [("workflow-config", args.workflow_config)])
    workflow_config = None
    if args.workflow_config is not None:
        import yaml

        try:
            with open(args.workflow_config) as fh:
                workflow_config = yaml.safe_load(fh)
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f"workflow-config: {args.workflow_config!r} is not readable "
                             f"YAML ({type(exc).__name__}: {exc})") from None
        if not isinstance(workflow_config, dict):
            raise ValueError(f"workflow-config: {args.workflow_config!r} does not hold a "
                             f"mapping of configuration keys")
    atomic_write_dataset(collect_runs(args.runs, workflow_config=workflow_config), args.out)
    return 0


def _analyse(args) -> int:
    from .analysis.collect import analyse_collection, metrics_table
    from .io import atomic_write_dataset, prepare_output, read_dataset

    prepare_output(args.out, inputs=[("runs", args.runs)])
    if args.csv:
        prepare_output(args.csv, "csv", inputs=[("runs", args.runs), ("out", args.out)])
    analysis = analyse_collection(read_dataset(args.runs, "runs"), n_cycles=args.cycles)
    atomic_write_dataset(analysis, args.out)
    if args.csv:
        from .io import atomic_path

        with atomic_path(args.csv) as tmp:
            metrics_table(analysis).to_csv(tmp, index=False)
    return 0


def _findings(args) -> int:
    import pandas as pd

    from .analysis.findings import findings_table
    from .io import atomic_path, prepare_output, read_dataset

    labels = args.labels or [str(p) for p in args.analyses]
    if len(labels) != len(args.analyses):
        raise ValueError(f"--labels: {len(labels)} labels for {len(args.analyses)} analyses")
    if len(set(labels)) != len(labels):
        raise ValueError("--labels: labels must be distinct")
    inputs = [("analysis", a) for a in args.analyses]
    prepare_output(args.out, "out", inputs=inputs)
    for fig in args.figure or []:
        prepare_output(fig, "figure", inputs=inputs + [("out", args.out)])
    if args.per_run:
        prepare_output(args.per_run, "per-run", inputs=inputs + [("out", args.out)])
    analyses = {}
    for label, path in zip(labels, args.analyses):
        analyses[label] = read_dataset(path, "analysis")
    table = findings_table(analyses)
    table.index.name = "label"
    with atomic_path(args.out) as tmp:
        table.to_csv(tmp)
    if args.per_run:
        from .analysis.findings import per_run

        rows = [per_run(ds).assign(label=label) for label, ds in analyses.items()]
        with atomic_path(args.per_run) as tmp:
            pd.concat(rows, ignore_index=True).to_csv(tmp, index=False)
    if args.figure:
        from .figures.figcalibration import plot_findings

        for fig in args.figure:
            plot_findings(table, fig)
    return 0


def _figure(args) -> int:
    from .figures import make_figure
    from .io import prepare_output

    prepare_output(args.out, inputs=[("runs", args.runs), ("analysis", args.analysis)])
    make_figure(args.name, args.runs, args.analysis, args.out)
    return 0


def _frequency(args) -> int:
    from .analysis.frequency import frequency_sweep
    from .io import atomic_write_dataset, prepare_output

    prepare_output(args.out, inputs=[("run", r) for r in args.runs])
    atomic_write_dataset(frequency_sweep(args.runs, n_cycles=args.cycles), args.out)
    return 0


def _frequency_figure(args) -> int:
    from .figures.figfrequency import make_frequency_figure
    from .io import prepare_output

    prepare_output(args.out, inputs=[("sweep", args.sweep)])
    make_frequency_figure(args.sweep, args.out)
    return 0


def _generate(args) -> int:
    from .networks.generate import GenerateConfig, generate_network
    from .provenance import provenance

    if args.brownian_mobility == "slender_body" and not args.unvalidated_brownian:
        # The SBT-mobility Brownian scheme has an O(1) equilibrium bias
        # (fibrenet.dynamics.brownian docstring); refuse unless the user opts in knowingly.
        raise ValueError("generate: --brownian-mobility slender_body is not validated (free "
                         "fibres miss the worm-like chain, see fibrenet.dynamics.brownian); pass "
                         "--unvalidated-brownian to run it anyway")

    cfg = GenerateConfig(
        n_fibres=args.n_fibres, box=args.box, n_tangent=args.n_tangent, n_uniform=args.n_uniform,
        radius=args.radius, kT=args.kT, bending_stiffness=args.ei, k_on=args.k_on,
        k_off=args.k_off, k_on_s=args.k_on_s, k_off_s=args.k_off_s,
        crosslink_stiffness=args.crosslink_stiffness, rest_length=args.rest_length, dt=args.dt,
        t_min=args.t_min, t_max=args.t_max, window=args.window, tolerance=args.tolerance,
        finite_part=args.mobility == "sbt", mobility_model=args.brownian_mobility,
        site_model=args.site_model, max_links_per_site=args.max_links_per_site,
        binding_site_width=args.binding_site_width, window_rule=args.window_rule,
        steric_eps0=args.steric_eps0, steric_delta=args.steric_delta,
        initial_clearance=args.initial_clearance)
    generate_network(cfg, args.seed, out=args.out,
                     provenance_attrs=provenance(config=vars(args) | {"func": None},
                                                 seed=args.seed),
                     checkpoint_path=args.checkpoint,
                     checkpoint_interval=args.checkpoint_interval,
                     stop_after_steps=args.stop_after_steps, force_resume=args.force_resume)
    return 0


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults shown in every --help (except flags and options whose help
    states their default); epilogs kept as written."""

    def _get_help_string(self, action):
        if action.default in (None, False) or isinstance(action, argparse._StoreTrueAction):
            return action.help
        return super()._get_help_string(action)


def _exit_code_text() -> str:
    return "exit status:\n" + "\n".join(f"  {k:>3}  {v}" for k, v in EXIT_CODES.items())


_UNITS = ("Units: fibre length l = 1, shear period 1/f = 1, viscosity mu = 1 (lengths in l, "
          "times in 1/f, EI and energies in mu f l^3, K_c in mu f l, stress in mu f).")


class _Parser(argparse.ArgumentParser):
    """Usage errors as one line (``fibrenet shear: error: ...``), exit status 2."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())} "
                     f"(see {self.prog} --help)\n")


def build_parser(defaults: bool = True) -> argparse.ArgumentParser:
    """The ``fibrenet`` parser; with ``defaults=False`` options left out of a
    command line are left out of its namespace too (which options were given)."""
    parser = _Parser(
        prog="fibrenet", formatter_class=_Formatter,
        description="Cross-linked semiflexible fibre networks in viscous oscillatory shear. "
                    + _UNITS, epilog=_exit_code_text())
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="debug logging, and tracebacks with errors")
    parser.add_argument("--version", action="version", version=f"fibrenet {__version__}")

    class _Sub(argparse._SubParsersAction):
        def add_parser(self, name, **kwargs):
            kwargs.setdefault("formatter_class", _Formatter)
            kwargs.setdefault("epilog", _exit_code_text())
            if "help" in kwargs:
                kwargs.setdefault("description", kwargs["help"] + ". " + _UNITS)
            return super().add_parser(name, **kwargs)

    parser.register("action", "parsers", _Sub)
    sub = parser.add_subparsers(dest="command", required=True)

    b = sub.add_parser("bench", help="time the core fibre step (us per fibre-step)")
    b.add_argument("--n-tangent", type=int, nargs="+", default=[8, 12, 16])
    b.add_argument("--fibres", type=int, nargs="+", default=[300, 3000])
    b.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    b.add_argument("--steps", type=int, default=20, help="steps per timing at 300 fibres")
    b.add_argument("--local-only", action="store_true", help="finite part off")
    b.set_defaults(func=_bench)

    s = sub.add_parser("shear", help="oscillatory shear of one network file")
    s.add_argument("network", help="network netCDF file (docs/formats.md)")
    s.add_argument("--out", required=True, help="output netCDF (written atomically)")
    s.add_argument("--ei", type=float, nargs="+", default=[6.557],
                   help="bending stiffness EI per subnetwork label, mu f l^3 (one value: all; "
                        "else exactly one per subnetwork)")
    s.add_argument("--amplitude", type=float, required=True, help="strain amplitude gamma_0")
    s.add_argument("--direction", choices=["x", "y", "z"], default="x",
                   help="flow direction (gradient: the next axis cyclically)")
    s.add_argument("--frequency", type=float, default=1.0, help="shear frequency f")
    s.add_argument("--cycles", type=float, default=20.0, help="number of shear cycles")
    s.add_argument("--dt", type=float, default=1e-4,
                   help="time step, 1/f (must divide 1/(frequency*samples-per-cycle))")
    s.add_argument("--fallback-dt", type=float, nargs="+", default=(), metavar="DT",
                   help="smaller time steps, decreasing: if the divergence guard stops the "
                        "run, start again from the network at the next one (recorded in the "
                        "output)")
    s.add_argument("--substeps-on-stop", type=int, default=0, metavar="K",
                   help="a step the divergence guard stops is first taken again as K steps "
                        "of dt/K (K >= 2), and the run goes on at dt (recorded in the "
                        "output); 0: off")
    s.add_argument("--samples-per-cycle", type=int, default=100, help="stress samples per cycle")
    s.add_argument("--crosslink-stiffness", type=float, default=800.0,
                   help="cross-linker spring constant K_c, mu f l")
    s.add_argument("--mobility", choices=["sbt", "local"], default="sbt",
                   help="sbt: local drag + finite part; local: local drag only")
    s.add_argument("--delta", type=float, default=0.1,
                   help="end regularisation of c(s), fraction of the fibre length")
    s.add_argument("--sterics", action=argparse.BooleanOptionalAction, default=False,
                   help="steric repulsion between fibres")
    s.add_argument("--steric-eps0", type=float, default=1.0,
                   help="steric strength eps0, mu f l^3 (the workflow uses 10)")
    s.add_argument("--steric-delta", type=float, default=None,
                   help="steric kernel width, l (default: the fibre radius)")
    s.add_argument("--steric-scheme", choices=["implicit", "explicit"], default="implicit",
                   help="implicit: steric contacts linearised in the coupled solve")
    s.add_argument("--steric-linearise", choices=["current", "predicted"], default="current",
                   help="implicit contacts linearised at X^n (current) or also again at the "
                        "step's first solution (predicted: second order, two solves a step)")
    s.add_argument("--relax-time", type=float, default=0.0,
                   help="time at zero strain before shearing, 1/f (relaxes construction "
                        "overlaps; 0: none)")
    s.add_argument("--relax-ramp", type=float, default=0.0,
                   help="fraction of the relaxation over which the steric strength rises "
                        "linearly to eps0 (0: full strength from the first step)")
    s.add_argument("--relax-dt", type=float, default=None,
                   help="time step of the zero-strain relaxation, 1/f (default: --dt)")
    s.add_argument("--link-scheme", choices=["explicit", "implicit"], default="explicit",
                   help="cross-linker time stepping (implicit: coupled PCG, larger dt)")
    s.add_argument("--time-scheme", choices=["backward_euler", "crank_nicolson", "bdf2"],
                   default="backward_euler",
                   help="first- or second-order time stepping (bdf2: second order, L-stable, "
                        "for implicit links; crank_nicolson: second order but crumples "
                        "Brownian-built networks; docs/decisions.md D10)")
    s.add_argument("--solver-rtol", type=float, default=None,
                   help="relative residual of the implicit-link PCG (default 25 dt^2, clipped "
                        "to [1e-12, 1e-4])")
    s.add_argument("--explicit-tension", action="store_true",
                   help="leave the tension's geometric stiffness explicit (older, conditionally "
                        "stable treatment; for comparisons)")
    s.add_argument("--theta", type=float, default=0.5,
                   help="implicitness of crank_nicolson, in [0.5, 1) (0.6 damps stiff modes)")
    s.add_argument("--hydrodynamics", action=argparse.BooleanOptionalAction, default=False,
                   help="inter-fibre hydrodynamics (periodic sheared Ewald sum, GMRES) in "
                        "every step; off: each fibre's own mobility, as the paper")
    s.add_argument("--hydro-tol", type=float, default=1e-3,
                   help="relative accuracy of the Ewald sum, in [1e-12, 1e-1]")
    s.add_argument("--hydro-rtol", type=float, default=1e-3,
                   help="GMRES relative residual per step, in (0, 1)")
    s.add_argument("--hydro-max-iter", type=int, default=40,
                   help="GMRES iterations per step; more stops the run")
    s.add_argument("--hydro-radius", type=float, default=None,
                   help="radius of the blobs of the inter-fibre sum, l (default: twice the "
                        "fibre radius)")
    s.add_argument("--hydro-start", choices=["extrapolated", "previous"], default="extrapolated",
                   help="GMRES start of a step: the linear extrapolation of the last two "
                        "inter-fibre velocities (default), or the previous step's velocity "
                        "(further from the answer: less accurate at a loose --hydro-rtol, more "
                        "iterations at a tight one; docs/decisions.md D36)")
    s.add_argument("--hydro-recycle", type=int, default=0,
                   help="GMRES directions kept from earlier steps to precondition the next "
                        "solves (0: none; docs/numerics.md)")
    s.add_argument("--hydro-relax", action=argparse.BooleanOptionalAction, default=True,
                   help="with --hydrodynamics, include them in the zero-strain relaxation "
                        "(default); --no-hydro-relax relaxes with each fibre's own mobility, so "
                        "that runs with and without them start the shear from the same state")
    s.add_argument("--checkpoint", default=None, help="checkpoint file (default OUT.ckpt.npz)")
    s.add_argument("--checkpoint-interval", type=float, default=300.0,
                   help="wall seconds between checkpoints (also written on SIGTERM/SIGINT and "
                        "on a numerical failure; inf: only then)")
    s.add_argument("--force-resume", action="store_true",
                   help="resume a checkpoint written by other fibrenet code (recorded in the "
                        "output)")
    s.add_argument("--variant", default=None,
                   help="label stored in the output (used by fibrenet collect)")
    s.add_argument("--stop-after-steps", type=int, default=None, help=argparse.SUPPRESS)
    s.set_defaults(func=_shear)

    c = sub.add_parser("collect", help="stack shear runs into one dataset")
    c.add_argument("runs", nargs="+", help="run files of fibrenet shear")
    c.add_argument("--out", required=True, help="collected netCDF (written atomically)")
    c.add_argument("--workflow-config", default=None,
                   help="YAML file of the workflow configuration, recorded in the output")
    c.set_defaults(func=_collect)

    a = sub.add_parser("analyse", help="Fourier and LAOS analysis of collected runs")
    a.add_argument("runs", help="collected runs (fibrenet collect)")
    a.add_argument("--out", required=True, help="analysis netCDF")
    a.add_argument("--csv", default=None, help="tidy CSV of the scalar metrics")
    a.add_argument("--cycles", type=int, default=5, help="last full cycles analysed")
    a.set_defaults(func=_analyse)

    fd = sub.add_parser("findings", help="the paper's findings, reproduced or not, per "
                                         "analysis (one CSV row each)")
    fd.add_argument("analyses", nargs="+", help="analysis files of fibrenet analyse")
    fd.add_argument("--labels", nargs="+", default=None,
                    help="one label per analysis (default: the file names)")
    fd.add_argument("--out", required=True, help="CSV, one row per analysis (written "
                                                 "atomically)")
    fd.add_argument("--figure", nargs="+", default=None,
                    help="also draw the table as a figure (.png and/or .pdf)")
    fd.add_argument("--per-run", default=None,
                    help="also a CSV of each run's value and verdict for every finding "
                         "with a per-run form (fibrenet.analysis.findings.per_run)")
    fd.set_defaults(func=_findings)

    fg = sub.add_parser("figure", help="draw one figure of the paper")
    fg.add_argument("name", help="2..11, sweep or lissajous_mechanism")
    fg.add_argument("--runs", required=True)
    fg.add_argument("--analysis", required=True)
    fg.add_argument("--out", required=True, help=".png or .pdf")
    fg.set_defaults(func=_figure)

    fq = sub.add_parser("frequency", help="first-harmonic moduli of runs at several "
                                          "frequencies (one variant, seed and direction)")
    fq.add_argument("runs", nargs="+", help="run files of fibrenet shear (--frequency)")
    fq.add_argument("--out", required=True, help="netCDF, dims (frequency, amplitude) "
                                                 "(written atomically)")
    fq.add_argument("--cycles", type=int, default=3,
                    help="last full cycles analysed in every run")
    fq.set_defaults(func=_frequency)

    ff = sub.add_parser("frequency-figure", help="draw G'_1, G''_1 against the frequency "
                                                 "from the output of fibrenet frequency")
    ff.add_argument("sweep", help="netCDF of fibrenet frequency")
    ff.add_argument("--out", required=True, help=".png or .pdf")
    ff.set_defaults(func=_frequency_figure)

    r = sub.add_parser("random-network", help="straight random fibres with nearby links "
                                              "(a quick test bed; the paper's networks come "
                                              "from fibrenet generate)")
    r.add_argument("--n-fibres", type=int, required=True)
    r.add_argument("--box", type=float, default=1.5)
    r.add_argument("--n-tangent", type=int, default=12)
    r.add_argument("--n-uniform", type=int, default=3)
    r.add_argument("--radius", type=float, default=0.008)
    r.add_argument("--link-cutoff", type=float, default=0.06)
    r.add_argument("--rest-length", type=float, default=None,
                   help="rest length of every link (default: the initial distance)")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--out", required=True)
    r.set_defaults(func=_random_network)
    g = sub.add_parser("generate", help="Brownian construction of a cross-linked network "
                                        "(its history in the same file, group 'history')")
    g.add_argument("--seed", type=int, required=True)
    g.add_argument("--n-fibres", type=int, default=300)
    g.add_argument("--box", type=float, default=1.5)
    g.add_argument("--n-tangent", type=int, default=9)
    g.add_argument("--n-uniform", type=int, default=3)
    g.add_argument("--radius", type=float, default=0.008)
    g.add_argument("--kT", type=float, default=0.328)
    g.add_argument("--ei", type=float, default=1.311, help="bending stiffness EI (soft)")
    g.add_argument("--k-on", type=float, default=50.0)
    g.add_argument("--k-off", type=float, default=0.1)
    g.add_argument("--k-on-s", type=float, default=50.0)
    g.add_argument("--k-off-s", type=float, default=0.1)
    g.add_argument("--crosslink-stiffness", type=float, default=800.0)
    g.add_argument("--rest-length", type=float, default=0.02)
    g.add_argument("--dt", type=float, default=1e-4)
    g.add_argument("--t-min", type=float, default=2.0,
                   help="no steady-state test before this time (stop at the first steady, "
                        "percolating sample from then on)")
    g.add_argument("--t-max", type=float, default=10.0,
                   help="time cap (warning if reached); --t-min T --t-max T builds for exactly "
                        "T (the paper's T_f = 7.5)")
    g.add_argument("--window", type=float, default=0.5, help="steady-state window")
    g.add_argument("--tolerance", type=float, default=0.03, help="steady-state tolerance")
    g.add_argument("--mobility", choices=["sbt", "local"], default="local")
    g.add_argument("--out", required=True, help="network netCDF (written atomically)")
    g.add_argument("--brownian-mobility", choices=["tangent_local", "slender_body"],
                   default="tangent_local",
                   help="mobility of the Brownian step (tangent_local: exact equilibrium)")
    g.add_argument("--site-model",
                   choices=["one_link_per_site", "one_link_per_pair", "exclusive",
                            "site_capacity"],
                   default="one_link_per_pair",
                   help="linker occupancy per binding site (see fibrenet.networks.kinetics)")
    g.add_argument("--max-links-per-site", type=int, default=3,
                   help="with one_link_per_pair: cap on links per site (0: unlimited)")
    g.add_argument("--binding-site-width", type=float, default=0.0,
                   help="with site_capacity: binding-site width w; a site holds ceil(ds/w) "
                        "bound linker ends, dangling ones included (0: 2^10)")
    g.add_argument("--window-rule", choices=["two_ell", "ell_plus_d"], default="two_ell",
                   help="with site_capacity: binding window when 2 sqrt(kT/K_c) > ell: "
                        "[0, 2 ell] or [0, ell + 2 sqrt(kT/K_c)]")
    g.add_argument("--steric-eps0", type=float, default=0.0,
                   help="steric strength during construction (0: off)")
    g.add_argument("--steric-delta", type=float, default=0.0,
                   help="steric kernel width (0: the fibre radius)")
    g.add_argument("--initial-clearance", type=float, default=0.0,
                   help="place the initial straight fibres at least this far apart "
                        "(0: plain uniform placement)")
    g.add_argument("--unvalidated-brownian", action="store_true",
                   help="allow --brownian-mobility slender_body (measured biased)")
    g.add_argument("--checkpoint", default=None, help="checkpoint file (default OUT.ckpt)")
    g.add_argument("--checkpoint-interval", type=float, default=300.0,
                   help="wall seconds between checkpoints (also written on SIGTERM/SIGINT)")
    g.add_argument("--force-resume", action="store_true",
                   help="resume a checkpoint written by other fibrenet code")
    g.add_argument("--stop-after-steps", type=int, default=None, help=argparse.SUPPRESS)
    g.set_defaults(func=_generate)
    if not defaults:
        for p in (parser, *sub.choices.values()):
            for action in p._actions:
                action.default = argparse.SUPPRESS
    return parser


def _given_options(argv) -> frozenset:
    """Destinations of the options that the command line `argv` sets itself."""
    return frozenset(vars(build_parser(defaults=False).parse_args(argv)))


def _classify(exc: BaseException) -> tuple[int, str]:
    """Exit status and kind of an exception raised by a command."""
    from .interrupts import Interrupted
    from .io import OutputError

    if isinstance(exc, Interrupted):
        return exc.exit_code, "interrupted"
    if isinstance(exc, KeyboardInterrupt):
        return 130, "interrupted"
    if isinstance(exc, OutputError):
        return 4, "output error"
    if isinstance(exc, FloatingPointError):          # FibreBlowUp and construction checks
        return 3, "numerical failure"
    if isinstance(exc, MemoryError):
        return 2, "bad input (out of memory)"
    if isinstance(exc, (ValueError, FileNotFoundError, IsADirectoryError,
                        NotADirectoryError, PermissionError)):
        return 2, "error"
    if isinstance(exc, OSError):
        return 4, "I/O error"
    return 1, "internal error"


def main(argv=None) -> int:
    from .interrupts import Interrupted
    from .provenance import code_version

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:              # usage errors (2), --help and --version (0)
        return int(exc.code or 0)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    # the code this process runs, as it is now (cached for every output)
    code_version()
    try:
        _check_switches(args, _given_options(argv))
        return args.func(args)
    except (Exception, KeyboardInterrupt, Interrupted) as exc:
        code, kind = _classify(exc)
        text = " ".join(str(exc).split()) or type(exc).__name__
        if code == 1:
            text = f"{type(exc).__name__}: {text} (rerun with --verbose for the traceback)"
        if args.verbose:
            import traceback

            traceback.print_exc()
        print(f"fibrenet {args.command}: {kind}: {text}", file=sys.stderr)
        return code


if __name__ == "__main__":
    sys.exit(main())
