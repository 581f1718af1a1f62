# Shared settings and helper functions (included first by the Snakefile).

import json
import os
import sys

# Every output goes under the folder `results` of the config ("results" for
# the full matrix, "results/smoke" for config/smoke.yaml, so that a smoke run
# never leaves data where the full figures go). Every rule writes its log under
# `logs` and its benchmark (wall time, memory) under <results>/benchmarks/
# (top-level benchmarks/ holds the benchmark scripts).
OUT = str(config.get("results", "results")).rstrip("/")
LOGS = str(config.get("logs", "logs")).rstrip("/")
BENCH = f"{OUT}/benchmarks"

SEEDS = [int(s) for s in config["seeds"]]
VARIANTS = list(config["variants"])
AMPLITUDES = [str(float(a)) for a in config["amplitudes"]]  # "0.05", "1.0"
DIRECTIONS = list(config["directions"])
SWEEP = config["sweep"]
SWEEP_AMPLITUDES = [str(float(a)) for a in SWEEP["amplitudes"]]

if SWEEP["variant"] not in config["variants"]:
    raise ValueError(
        f"config key 'sweep.variant': {SWEEP['variant']!r} is not one of "
        f"the variants {VARIANTS}"
    )

# What the schema cannot express, checked here so that `snakemake -n`
# refuses the config at once (as `fibrenet shear` would refuse every run):
# the shear time step and each fallback step, decreasing from it, must divide
# the sampling interval 1/(f * samples_per_cycle) (f = 1); and the runs must
# hold a closed cycle (samples_per_cycle + 1 samples) for the analysis.
_SPC = float(config["shear"].get("samples_per_cycle", 100))
_previous = None
for _key, _dt in [("shear.dt", config["shear"]["dt"])] + [
        ("shear.fallback_dt", d) for d in config["shear"].get("fallback_dt", [])]:
    _steps = 1.0 / (_SPC * float(_dt))
    if abs(_steps - round(_steps)) > 1e-6 * _steps or round(_steps) < 1:
        raise ValueError(
            f"config key '{_key}': {_dt} does not divide the sampling "
            f"interval 1/samples_per_cycle = {1.0 / _SPC:g}"
        )
    if _previous is not None and not _dt < _previous:
        raise ValueError(
            f"config key 'shear.fallback_dt': {config['shear']['fallback_dt']} must "
            f"decrease from shear.dt = {config['shear']['dt']}"
        )
    _previous = _dt
if float(config["shear"]["cycles"]) * _SPC < _SPC + 1:
    raise ValueError(
        f"config key 'shear.cycles': {config['shear']['cycles']} cycles hold no closed "
        f"cycle of samples_per_cycle + 1 samples to analyse (at least 1 + 1/samples_per_cycle)"
    )

# theta sets the implicitness of crank_nicolson only (`fibrenet shear`
# refuses another value with another scheme; refused here before any job)
if config["shear"]["theta"] != 0.5 and config["shear"]["time_scheme"] != "crank_nicolson":
    raise ValueError(
        f"config key 'shear.theta': {config['shear']['theta']} has no effect with "
        f"time_scheme {config['shear']['time_scheme']} (crank_nicolson only)"
    )

# sub-stepping a stopped step is for runs without inter-fibre hydrodynamics
if config["shear"].get("substeps_on_stop", 0) and config["shear"].get("hydrodynamics", False):
    raise ValueError(
        "config key 'shear.substeps_on_stop': not available with 'shear.hydrodynamics: "
        "true' (the coupled step's GMRES start follows the sequence of steps)"
    )

RUN = OUT + "/runs/{variant}/gamma{amplitude}/{direction}/seed{seed}.nc"
MATRIX_RUNS = expand(
    RUN, variant=VARIANTS, amplitude=AMPLITUDES, direction=DIRECTIONS, seed=SEEDS
)
SWEEP_RUNS = expand(
    RUN,
    variant=SWEEP["variant"],
    amplitude=SWEEP_AMPLITUDES,
    direction=SWEEP["direction"],
    seed=SWEEP["seed"],
)

MATRIX_FIGURES = [str(n) for n in range(2, 12)] + ["lissajous_mechanism", "normal"]
SWEEP_FIGURES = ["sweep"]
# figure name -> folder holding the runs.nc / analysis.nc it plots
FIGURE_DATA = {name: f"{OUT}/" for name in MATRIX_FIGURES}
FIGURE_DATA.update({name: f"{OUT}/sweep/" for name in SWEEP_FIGURES})


def threads_for(step):
    return int(config.get("threads", {}).get(step, 1))


def resources_for(step, key, default):
    return int(config.get("resources", {}).get(step, {}).get(key, default))


#: the shell command of every shear rule (matrix, calibration, frequency sweep):
#: its params give `ei` and `options` (`shear_options`, plus `--frequency` if any)
SHEAR_SHELL = (
    "export NUMBA_NUM_THREADS={threads}; "
    "fibrenet shear {input.network} --out {output} --ei {params.ei} "
    "--amplitude {wildcards.amplitude} --direction {wildcards.direction} "
    "{params.options} --variant {wildcards.variant} > {log} 2>&1"
)
#: the shell command of every network rule: its params give `command` (`network_args`)
NETWORK_SHELL = (
    "export NUMBA_NUM_THREADS={threads}; "
    "(date; "
    "fibrenet {params.command} --out {output} && python -m fibrenet.networks.summary {output}; "
    "status=$?; date; exit $status) > {log} 2>&1"
)


def network_args(net, seed):
    """`fibrenet generate` (Brownian construction) or `random-network` (test
    bed) arguments for the network settings `net` (a `network` section)."""
    command = "random-network" if net["builder"] == "random" else "generate"
    args = (
        f"{command} --seed {seed} --n-fibres {net['n_fibres']} "
        f"--box {net['box']} --n-tangent {net['n_tangent']}"
    )
    if "radius" in net:
        args += f" --radius {net['radius']}"
    if command == "random-network" and "link_cutoff" in net:
        args += f" --link-cutoff {net['link_cutoff']}"
    if command == "generate":
        site_model = net.get("site_model", "one_link_per_pair")
        args += f" --site-model {site_model}"
        if site_model == "site_capacity":
            args += (
                f" --binding-site-width {net.get('binding_site_width', 0.0)}"
                f" --window-rule {net.get('window_rule', 'two_ell')}"
            )
        else:
            args += f" --max-links-per-site {net.get('max_links_per_site', 3)}"
        for key in ("dt", "t_min", "t_max", "steric_eps0"):
            if key in net:
                args += f" --{key.replace('_', '-')} {net[key]}"
    return args


def network_command(wildcards):
    """The matrix's network command for one seed."""
    return network_args(config["network"], wildcards.seed)


def shear_ei(wildcards):
    """EI per subnetwork label, space separated, for `--ei`."""
    return " ".join(str(e) for e in config["variants"][wildcards.variant]["ei"])


def steric_args(sh=None):
    """Sterics and zero-strain relaxation options of `fibrenet shear` for the
    shear settings `sh` (default: the config's `shear` section).

    One string, and exactly "--no-sterics" with sterics off and no
    relaxation, so that runs made before these options existed are not
    rerun by Snakemake's params trigger.
    """
    sh = config["shear"] if sh is None else sh
    if sh.get("sterics", False):
        out = (f"--sterics --steric-eps0 {sh.get('steric_eps0', 1.0)} "
               f"--steric-scheme {sh.get('steric_scheme', 'implicit')}")
        lin = sh.get("steric_linearise", "current")
        if lin != "current":
            out += f" --steric-linearise {lin}"
    else:
        out = "--no-sterics"
    relax = sh.get("relax_time", 0.0)
    ramp = sh.get("relax_ramp", 0.0)
    relax_dt = sh.get("relax_dt")
    return (out + (f" --relax-time {relax}" if relax else "")
            + (f" --relax-ramp {ramp}" if relax and ramp else "")
            + (f" --relax-dt {relax_dt}" if relax and relax_dt else ""))


def shear_options(sh):
    """Every `fibrenet shear` option set by the shear settings `sh` (a
    `shear` section), except amplitude, direction, EI and variant
    (`--fallback-dt`, `--substeps-on-stop` and the inter-fibre hydrodynamics
    only when set, so that
    runs made without them are not rerun by the params trigger)."""
    return (
        f"--cycles {sh['cycles']} --dt {sh['dt']} "
        f"--samples-per-cycle {sh.get('samples_per_cycle', 100)} "
        f"--crosslink-stiffness {sh.get('crosslink_stiffness', 800.0)} "
        f"--mobility {sh.get('mobility', 'sbt')} {steric_args(sh)} "
        f"--link-scheme {sh.get('link_scheme', 'explicit')} "
        f"--time-scheme {sh.get('time_scheme', 'backward_euler')} "
        f"--theta {sh.get('theta', 0.5)}"
        + (" --fallback-dt " + " ".join(str(d) for d in sh["fallback_dt"])
           if sh.get("fallback_dt") else "")
        + (f" --substeps-on-stop {sh['substeps_on_stop']}" if sh.get("substeps_on_stop") else "")
        + (f" --hydrodynamics --hydro-tol {sh.get('hydro_tol', 1e-3)} "
           f"--hydro-rtol {sh.get('hydro_rtol', 1e-3)} "
           f"--hydro-max-iter {sh.get('hydro_max_iter', 40)}"
           + (f" --hydro-radius {sh['hydro_radius']}" if "hydro_radius" in sh else "")
           + f" --hydro-start {sh.get('hydro_start', 'extrapolated')}"
           + (f" --hydro-recycle {sh['hydro_recycle']}" if sh.get("hydro_recycle") else "")
           + ("" if sh.get("hydro_relax", True) else " --no-hydro-relax")
           if sh.get("hydrodynamics") else "")
    )


def figure_module(name):
    """The figure's plotting module, an input of its rule: editing it reruns
    only that figure (Snakemake's default `input` rerun trigger)."""
    return [f"src/fibrenet/figures/fig{name}.py"]


def source_files(*names):
    """fibrenet modules (src/fibrenet/NAME) as inputs, those present in this
    checkout (a copy of the workflow without the sources still plans)."""
    paths = [f"src/fibrenet/{name}" for name in names]
    return [p for p in paths if os.path.exists(p)]
