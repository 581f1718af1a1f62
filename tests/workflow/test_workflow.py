"""The Snakemake workflow: dry runs of the full and smoke configs, config validation.

Each test runs Snakemake (the one installed with this interpreter) in a
temporary copy of the workflow files, so `.snakemake/` never lands in the
checkout. No job is executed.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("snakemake")

REPO = Path(__file__).resolve().parents[2]
WORKFLOW_FILES = ["Snakefile", "workflow", "config", "profiles"]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    d = tmp_path_factory.mktemp("workflow")
    for name in WORKFLOW_FILES:
        src = REPO / name
        if src.is_dir():
            shutil.copytree(src, d / name)
        else:
            shutil.copy2(src, d / name)
    figures = REPO / "src" / "fibrenet" / "figures"
    if figures.is_dir():
        shutil.copytree(figures, d / "src" / "fibrenet" / "figures")
    return d


def snakemake(workdir, *args):
    return subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=workdir, capture_output=True, text=True, timeout=120,
    )


def job_counts(stdout):
    """{rule: count} from the 'Job stats' table of a dry run."""
    table = stdout.split("Job stats:")[1]
    return {m[1]: int(m[2]) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)}


def test_full_matrix_dry_run(workdir):
    res = snakemake(workdir, "-n", "--quiet", "rules")
    assert res.returncode == 0, res.stderr + res.stdout
    counts = job_counts(res.stdout)
    assert counts["network"] == 3
    assert counts["shear"] == 90
    assert counts["collect"] == 1 and counts["analyse"] == 1
    figures = {r for r in counts if r.startswith("figure_")}
    assert figures == ({f"figure_{n}" for n in range(2, 12)}
                       | {"figure_lissajous_mechanism", "figure_normal"})


def test_full_matrix_shell_commands(workdir):
    res = snakemake(workdir, "-n", "--printshellcmds")
    assert res.returncode == 0, res.stderr + res.stdout
    out = res.stdout
    shear = [line for line in out.splitlines() if "fibrenet shear " in line]
    assert len(shear) == 90
    assert all("NUMBA_NUM_THREADS=" in line for line in shear)
    assert any("--ei 6.557 1.311 " in line and "gamma1.0/z/seed3.nc" in line for line in shear)
    assert any("--amplitude 0.05 --direction y" in line for line in shear)
    assert len(re.findall(r"fibrenet generate --seed \d ", out)) == 3
    assert "fibrenet collect " in out and "--out results/runs.nc" in out
    assert "--out results/analysis.nc --csv results/metrics.csv" in out
    assert "fibrenet figure 7 --runs results/runs.nc --analysis results/analysis.nc" in out
    assert "--out results/figures/fig11.png" in out and "--out results/figures/fig11.pdf" in out
    assert "fibrenet figure normal --runs results/runs.nc --analysis results/analysis.nc" in out
    # the calibration's choice: 5 ends per site, sterics after a ramped
    # zero-strain relaxation, the guard's fallback step
    assert all("--sterics --steric-eps0 10.0 --steric-scheme implicit --relax-time 0.1 "
               "--relax-ramp 0.5 " in line and "--fallback-dt 0.001 " in line for line in shear)
    generate = [line for line in out.splitlines() if "fibrenet generate " in line]
    assert all("--binding-site-width 0.1 " in line and "--dt 5e-05 " in line for line in generate)


def test_nosterics_layer_plans_the_matrix_without_sterics(workdir):
    """config/nosterics.yaml: the 90 runs at 8 ends per site without sterics,
    relaxation or fallback, into results/nosterics."""
    res = snakemake(workdir, "-n", "--printshellcmds", "--configfile", "config/nosterics.yaml")
    assert res.returncode == 0, res.stderr + res.stdout
    lines = res.stdout.splitlines()
    shear = [line for line in lines if "fibrenet shear " in line]
    assert len(shear) == 90
    assert all("--no-sterics " in line and "--relax-time" not in line
               and "--fallback-dt" not in line and "results/nosterics/runs/" in line
               for line in shear)
    generate = [line for line in lines if "fibrenet generate " in line]
    assert len(generate) == 3
    assert all("--binding-site-width 0.0625 " in line and "--dt 2.5e-05 " in line
               for line in generate)


def test_hydrodynamics_layer_plans_the_seed1_runs_with_the_interactions(workdir, tmp_path):
    """config/hydrodynamics.yaml: one network, the 5 variants at both
    amplitudes in flow x (10 runs of 6 cycles), each with the inter-fibre
    hydrodynamics at Ewald tol 1e-3 and GMRES rtol 1e-2, into its own folder;
    the matrix's runs keep their command (no hydrodynamics options).  The
    GMRES start is passed with the inter-fibre options: the layer keeps the
    previous velocity (as its runs were made), a layer without a start gets
    the default extrapolation."""
    def plan(target, *configs):
        res = snakemake(workdir, "-n", "--printshellcmds", target, "--configfile", *configs)
        assert res.returncode == 0, res.stderr + res.stdout
        return res.stdout, [line for line in res.stdout.splitlines() if "fibrenet shear " in line]

    findings = "results/hydrodynamics/matrix_findings.csv"
    stdout, shear = plan(findings, "config/hydrodynamics.yaml")
    assert len(shear) == 10
    assert all("--cycles 6 " in line and "--direction x " in line
               and "--hydrodynamics --hydro-tol 0.001 --hydro-rtol 0.01 --hydro-max-iter 100"
               in line and "results/hydrodynamics/runs/" in line for line in shear)
    # on the network of the matrix without sterics, as that matrix's runs
    assert all("--no-sterics " in line and "--fallback-dt" not in line for line in shear)
    assert "--binding-site-width 0.0625 --window-rule two_ell --dt 2.5e-05 " in stdout
    assert all("--hydro-max-iter 100 --hydro-start previous " in line for line in shear)
    layer = tmp_path / "start.yaml"
    layer.write_text("shear: {hydro_start: extrapolated}\n")
    _, shear = plan(findings, "config/hydrodynamics.yaml", str(layer))
    assert len(shear) == 10 and all("--hydro-start extrapolated " in line for line in shear)
    assert not any("--hydro-recycle" in line for line in shear)
    layer.write_text("shear: {hydro_start: extrapolated, hydro_recycle: 30}\n")
    _, shear = plan(findings, "config/hydrodynamics.yaml", str(layer))
    assert len(shear) == 10 and all("--hydro-recycle 30" in line for line in shear)
    # the matrix with the interactions switched on and no start named
    layer.write_text("results: results/hi_default\nshear: {hydrodynamics: true}\n")
    _, shear = plan("runs", str(layer))
    assert len(shear) == 90 and all("--hydro-start extrapolated " in line for line in shear)
    matrix = snakemake(workdir, "-n", "--printshellcmds", "runs")
    assert matrix.returncode == 0, matrix.stderr + matrix.stdout
    assert "--hydro" not in matrix.stdout


@pytest.mark.parametrize("layer,relax", [("hydro_sterics", ""),
                                         ("hydro_samestart", "--no-hydro-relax"),
                                         ("hydro_predicted", "--no-hydro-relax")])
def test_hydro_sterics_layer_plans_the_matrix_model_with_the_interactions(workdir, layer, relax):
    """config/hydro_sterics.yaml: the matrix's model (sterics after the
    relaxation, the fallback step, 5 ends per site, 8 cycles) with the
    inter-fibre hydrodynamics, seed 1 in flows x, y and z, into
    results/hydro_sterics; config/hydro_samestart.yaml the same with the
    relaxation made without the interactions, into results/hydro_samestart;
    config/hydro_predicted.yaml that with the second-order contacts and
    the relaxation of config/predicted.yaml, into results/hydro_predicted."""
    res = snakemake(workdir, "-n", "--printshellcmds", f"results/{layer}/matrix_findings.csv",
                    "--configfile", f"config/{layer}.yaml")
    assert res.returncode == 0, res.stderr + res.stdout
    lines = res.stdout.splitlines()
    shear = [line for line in lines if "fibrenet shear " in line]
    assert len(shear) == 30
    assert sorted(line.split("--direction ")[1][0] for line in shear) == ["x"] * 10 + ["y"] * 10 + ["z"] * 10
    assert all("--cycles 8 " in line
               and "--sterics --steric-eps0 10.0 --steric-scheme implicit " in line
               and "--relax-time 0.1 " in line and "--fallback-dt 0.001 " in line
               and "--hydrodynamics --hydro-tol 0.001 --hydro-rtol 0.01 --hydro-max-iter 100 "
               "--hydro-start extrapolated " in line
               and f"results/{layer}/runs/" in line and "/seed1.nc" in line
               and (relax in line if relax else "hydro-relax" not in line)
               and (("--steric-linearise predicted " in line
                     and "--relax-ramp 0.5 --relax-dt 0.0005 " in line)
                    == (layer == "hydro_predicted"))
               for line in shear)
    generate = [line for line in lines if "fibrenet generate " in line]
    assert len(generate) == 1
    assert "--binding-site-width 0.1 " in generate[0] and "--dt 5e-05 " in generate[0]


def test_substeps_on_stop_reaches_the_runs_and_is_refused_with_hydrodynamics(workdir, tmp_path):
    """``shear.substeps_on_stop: 2`` adds `--substeps-on-stop 2` to every
    shear run (the matrix without it keeps its command); with the inter-fibre
    hydrodynamics `snakemake -n` refuses the config by its key."""
    layer = tmp_path / "sub.yaml"
    layer.write_text("results: results/sub\nshear: {substeps_on_stop: 2}\n")
    res = snakemake(workdir, "-n", "--printshellcmds", "runs", "--configfile", str(layer))
    assert res.returncode == 0, res.stderr + res.stdout
    shear = [line for line in res.stdout.splitlines() if "fibrenet shear " in line]
    assert len(shear) == 90 and all("--fallback-dt 0.001 --substeps-on-stop 2 " in line
                                    for line in shear)
    matrix = snakemake(workdir, "-n", "--printshellcmds", "runs")
    assert matrix.returncode == 0 and "--substeps-on-stop" not in matrix.stdout
    layer.write_text("results: results/sub\nshear: {substeps_on_stop: 2, hydrodynamics: true}\n")
    res = snakemake(workdir, "-n", "runs", "--configfile", str(layer))
    assert res.returncode != 0
    assert "shear.substeps_on_stop" in res.stderr + res.stdout
    layer.write_text("results: results/sub\nshear: {substeps_on_stop: 1}\n")
    res = snakemake(workdir, "-n", "runs", "--configfile", str(layer))
    assert res.returncode != 0 and "substeps_on_stop" in res.stderr + res.stdout


def test_hydro_predicted_dt_layer_plans_the_pairs_at_the_fallback_step(workdir):
    """config/hydro_predicted_dt1e-3.yaml, layered on hydro_predicted.yaml:
    the same coupled runs at dt = 1e-3 (the step their references fell back
    to), falling back to 5e-4, into results/hydro_predicted_dt1e-3."""
    target = "results/hydro_predicted_dt1e-3/runs/single_lp5/gamma1.0/x/seed1.nc"
    res = snakemake(workdir, "-n", "--printshellcmds", target, "--configfile",
                    "config/hydro_predicted.yaml", "config/hydro_predicted_dt1e-3.yaml")
    assert res.returncode == 0, res.stderr + res.stdout
    shear = [line for line in res.stdout.splitlines() if "fibrenet shear " in line]
    assert len(shear) == 1
    line = shear[0]
    assert f"--out {target} " in line
    assert "--dt 0.001 " in line and "--fallback-dt 0.0005 " in line
    assert "--steric-linearise predicted " in line and "--relax-dt 0.0005 " in line
    assert "--hydrodynamics " in line and "--no-hydro-relax" in line
    # with blobs of 3a for the runs that stop with 2a
    target = "results/hydro_predicted_blobs3a/runs/single_lp10/gamma1.0/x/seed1.nc"
    res = snakemake(workdir, "-n", "--printshellcmds", target, "--configfile",
                    "config/hydro_predicted.yaml", "config/hydro_predicted_dt1e-3.yaml",
                    "config/hydro_predicted_blobs3a.yaml")
    assert res.returncode == 0, res.stderr + res.stdout
    shear = [line for line in res.stdout.splitlines() if "fibrenet shear " in line]
    assert len(shear) == 1 and f"--out {target} " in shear[0]
    assert "--dt 0.001 " in shear[0] and "--hydro-radius 0.024 " in shear[0]
    # their references at the same step: config/predicted_dt1e-3.yaml
    target = "results/predicted_dt1e-3/runs/single_lp10/gamma1.0/x/seed1.nc"
    res = snakemake(workdir, "-n", "--printshellcmds", target, "--configfile",
                    "config/predicted.yaml", "config/predicted_dt1e-3.yaml")
    assert res.returncode == 0, res.stderr + res.stdout
    shear = [line for line in res.stdout.splitlines() if "fibrenet shear " in line]
    assert len(shear) == 1 and f"--out {target} " in shear[0]
    assert "--dt 0.001 " in shear[0] and "--fallback-dt 0.0005 " in shear[0]
    assert "--steric-linearise predicted " in shear[0] and "--hydrodynamics" not in shear[0]


def test_predicted_layer_plans_the_matrix_with_the_second_order_contacts(workdir):
    """config/predicted.yaml: the 90 runs of the matrix with the contacts
    linearised again at each step's first solution and the relaxation at
    dt = 5e-4, into results/predicted; the default matrix keeps its command."""
    res = snakemake(workdir, "-n", "--printshellcmds", "--configfile", "config/predicted.yaml")
    assert res.returncode == 0, res.stderr + res.stdout
    shear = [line for line in res.stdout.splitlines() if "fibrenet shear " in line]
    assert len(shear) == 90
    assert all("--steric-linearise predicted " in line and "--relax-ramp 0.5 --relax-dt 0.0005 "
               in line and "results/predicted/runs/" in line for line in shear)
    matrix = snakemake(workdir, "-n", "--printshellcmds", "runs")
    assert "--steric-linearise" not in matrix.stdout and "--relax-dt" not in matrix.stdout


def test_cycles20_layer_plans_the_flow_x_runs_at_100pc_for_20_cycles(workdir):
    res = snakemake(workdir, "-n", "--printshellcmds", "results/cycles20/matrix_findings.csv",
                    "--configfile", "config/cycles20.yaml")
    assert res.returncode == 0, res.stderr + res.stdout
    shear = [line for line in res.stdout.splitlines() if "fibrenet shear " in line]
    assert len(shear) == 15
    assert all("--amplitude 1.0 --direction x --cycles 20 " in line and "--sterics " in line
               and "results/cycles20/runs/" in line for line in shear)


def test_sweep_target(workdir):
    res = snakemake(workdir, "sweep", "-n", "--quiet", "rules")
    assert res.returncode == 0, res.stderr + res.stdout
    counts = job_counts(res.stdout)
    assert counts["shear"] >= 6 and counts["network"] == 1
    assert counts["figure_sweep"] == 1


def test_frequency_sweep_target(workdir):
    """7 frequencies x 2 amplitudes on the matrix's seed-1 network, each run at
    dt = 1/(f * 500) with --frequency f and the config's other shear options;
    one analysis of all 14 runs and one figure."""
    res = snakemake(workdir, "frequency_sweep", "-n", "--printshellcmds")
    assert res.returncode == 0, res.stderr + res.stdout
    counts = job_counts(res.stdout)
    assert counts == {"network": 1, "frequency_shear": 14, "frequency_analyse": 1,
                      "figure_frequency": 1, "frequency_sweep": 1, "total": 18}
    out = res.stdout
    shear = [line for line in out.splitlines() if "fibrenet shear " in line]
    assert len(shear) == 14
    seen = set()
    for line in shear:
        f = float(re.search(r"--frequency (\S+)", line)[1])
        dt = float(re.search(r"--dt (\S+)", line)[1])
        amp = float(re.search(r"--amplitude (\S+)", line)[1])
        assert dt == pytest.approx(1.0 / (f * 500), rel=1e-12), line
        assert f"results/frequency/single_lp10/f{f}/gamma{amp}/x/seed1.nc" in line
        assert "results/networks/seed1.nc" in line and "--direction x" in line
        assert "--cycles 5 " in line and "--samples-per-cycle 100 " in line
        assert "--time-scheme bdf2" in line and "--variant single_lp10" in line
        seen.add((f, amp))
    assert seen == {(f, a) for f in (0.1, 0.2, 0.5, 1, 2, 5, 10) for a in (0.05, 1.0)}
    analyse = [line for line in out.splitlines() if "fibrenet frequency " in line]
    assert len(analyse) == 1 and analyse[0].count("results/frequency/single_lp10/") == 14
    assert "--cycles 3 --out results/frequency/frequency.nc" in analyse[0]
    assert ("fibrenet frequency-figure results/frequency/frequency.nc "
            "--out results/figures/figfrequency.png" in out)
    assert "--out results/figures/figfrequency.pdf" in out


def test_smoke_config_dry_run(workdir):
    res = snakemake(workdir, "-n", "--printshellcmds", "--configfile", "config/smoke.yaml")
    assert res.returncode == 0, res.stderr + res.stdout
    counts = job_counts(res.stdout)
    assert counts["network"] == 1
    assert counts["shear"] == 5 * 2 * 3
    assert "--n-fibres 12 " in res.stdout


@pytest.mark.parametrize("config, key", [
    ("amplitudes: [-1]\n", "amplitudes"),
    ("shear: {cycles: 20, dt: 0.0}\n", "dt"),
    ("directions: [x, w]\n", "directions"),
    ("nfibres: 300\n", "nfibres"),  # unknown (misspelt) top-level key
])
def test_bad_config_value_names_key(workdir, tmp_path, config, key):
    bad = tmp_path / "bad.yaml"
    bad.write_text(config)
    res = snakemake(workdir, "-n", "--configfile", str(bad))
    assert res.returncode != 0
    err = res.stderr + res.stdout
    assert "Error validating config file" in err
    assert key in err


def test_missing_seeds_names_key(workdir, tmp_path):
    text = (REPO / "config" / "config.yaml").read_text()
    bad = tmp_path / "noseeds.yaml"
    bad.write_text(re.sub(r"^seeds:.*$", "", text, flags=re.M))
    res = snakemake(workdir, "-n", "--configfile", str(bad), "--replace-workflow-config")
    assert res.returncode != 0
    assert "'seeds' is a required property" in res.stderr + res.stdout


@pytest.mark.parametrize("config, message", [
    ("shear: {cycles: 20, dt: 0.003}\n", "'shear.dt': 0.003 does not divide"),
    ("shear: {cycles: 20, dt: 0.002, samples_per_cycle: 300}\n", "'shear.dt'"),
    ("shear: {cycles: 20, dt: 0.002, fallback_dt: [0.005]}\n",
     "'shear.fallback_dt': [0.005] must decrease from shear.dt = 0.002"),
    ("shear: {cycles: 20, dt: 0.002, fallback_dt: [0.001, 0.0003]}\n",
     "'shear.fallback_dt': 0.0003 does not divide"),
    ("shear: {cycles: 0.5, dt: 0.002}\n", "'shear.cycles': 0.5 cycles hold no closed cycle"),
    ("shear: {cycles: 20, dt: 0.002, theta: 0.6}\n",
     "'shear.theta': 0.6 has no effect with time_scheme bdf2"),
    ("shear: {hydro_tol: 1.0e-4, hydro_start: previous}\n",
     "config keys shear.hydro_start, shear.hydro_tol: no effect without "
     "'shear.hydrodynamics: true'"),
    ("sweep: {variant: nope, seed: 1, direction: x, amplitudes: [0.05]}\n", "'sweep.variant'"),
    ("frequency_sweep: {variant: nope, seed: 1, direction: x, amplitudes: [0.05],"
     " frequencies: [1], cycles: 5, steps_per_cycle: 500}\n", "'frequency_sweep.variant'"),
    ("frequency_sweep: {variant: single_lp10, seed: 1, direction: x, amplitudes: [0.05],"
     " frequencies: [1], cycles: 5, steps_per_cycle: 250}\n",
     "'frequency_sweep.steps_per_cycle': 250 is not a multiple of shear.samples_per_cycle"),
    ("frequency_sweep: {variant: single_lp10, seed: 1, direction: x, amplitudes: [0.05],"
     " frequencies: [1], cycles: 2, steps_per_cycle: 500, analysed_cycles: 3}\n",
     "'frequency_sweep.analysed_cycles'"),
])
def test_dry_run_refuses_configs_the_schema_cannot(workdir, tmp_path, config, message):
    """Checks beyond the schema run at parse time, so `snakemake -n` refuses the
    config before any job, and nothing in the workflow folder changes."""
    bad = tmp_path / "bad.yaml"
    bad.write_text(config)
    before = {p: p.read_bytes() for p in (workdir / "config").iterdir()}
    res = snakemake(workdir, "-n", "--configfile", str(bad))
    assert res.returncode != 0
    assert message in res.stderr + res.stdout
    assert {p: p.read_bytes() for p in (workdir / "config").iterdir()} == before


def test_calibration_target(workdir):
    """config/calibration.yaml: 9 networks shared by 14 points, 6 runs per point,
    one findings table and figure; the construction and shear options reach the
    commands."""
    res = snakemake(workdir, "calibration", "-n", "--printshellcmds",
                    "--configfile", "config/calibration.yaml")
    assert res.returncode == 0, res.stderr + res.stdout
    counts = job_counts(res.stdout)
    assert counts["calibration_network"] == 9
    assert counts["calibration_shear"] == 14 * 3 * 2
    assert counts["calibration_analyse"] == 14 and counts["calibration_findings"] == 1
    out = res.stdout
    assert ("--n-tangent 9 --site-model site_capacity --binding-site-width 0.0625 "
            "--window-rule two_ell --dt 2.5e-05 --t-max 7.5 --out results/calibration/networks/w0.0625_n9/"
            in out)
    shear = [line for line in out.splitlines() if "fibrenet shear " in line]
    eps10 = [line for line in shear if "/w0.0625_n9_eps10/" in line]
    assert len(eps10) == 6
    assert all("--sterics --steric-eps0 10.0" in line and "--relax-time 0.1" in line
               and "--cycles 6 " in line and "networks/w0.0625_n9/seed1.nc" in line
               for line in eps10)
    assert all("--no-sterics" in line for line in shear if "_eps0/" in line)
    assert "fibrenet findings " in out and "--figure results/calibration/figures/" in out


@pytest.mark.parametrize("config, message", [
    ("calibration: {seeds: [1], directions: [x], variants: [single_lp10], amplitudes: [1.0],"
     " cycles: 2, networks: {a: {n_tangent: 9}}, points: {p: {network: b}}}\n",
     "'calibration.points.p.network'"),
    ("calibration: {seeds: [1], directions: [x], variants: [nope], amplitudes: [1.0],"
     " cycles: 2, networks: {a: {n_tangent: 9}}, points: {p: {network: a}}}\n",
     "'calibration.variants'"),
    ("calibration: {seeds: [1], directions: [x], variants: [single_lp10], amplitudes: [1.0],"
     " cycles: 2, networks: {a: {n_tangnt: 9}}, points: {p: {network: a}}}\n",
     "n_tangnt"),
])
def test_calibration_config_errors_name_the_key(workdir, tmp_path, config, message):
    bad = tmp_path / "bad.yaml"
    bad.write_text(config)
    res = snakemake(workdir, "calibration", "-n", "--configfile", str(bad))
    assert res.returncode != 0
    assert message in res.stderr + res.stdout


def test_schema_dataclass_and_cli_share_their_shear_defaults():
    """One set of defaults: every `shear` key of the schema with a default
    has the same default in `ShearConfig` and in `fibrenet shear`."""
    import dataclasses

    import yaml

    from fibrenet.cli import build_parser
    from fibrenet.runs.shear import ShearConfig

    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    props = schema["properties"]["shear"]["properties"]
    fields = {f.name: f.default for f in dataclasses.fields(ShearConfig)}
    # the CLI's defaults: what `fibrenet shear` parses when only the required
    # arguments are given
    cli = vars(build_parser().parse_args(["shear", "net.nc", "--out", "o.nc",
                                          "--amplitude", "0.05"]))
    checked = []
    for key, spec in props.items():
        if "default" not in spec or key not in fields:
            continue
        default = tuple(spec["default"]) if isinstance(spec["default"], list) else spec["default"]
        assert default == fields[key], (key, spec["default"], fields[key])
        assert cli[key] == fields[key], (key, cli[key], fields[key])
        checked.append(key)
    assert {"sterics", "link_scheme", "time_scheme", "steric_eps0", "relax_time",
            "samples_per_cycle", "crosslink_stiffness", "theta", "fallback_dt"} <= set(checked)
