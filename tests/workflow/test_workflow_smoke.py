"""End-to-end smoke run of the Snakemake workflow (config/smoke.yaml).

Runs every rule for real on a tiny matrix in a temporary copy of the
workflow (or adopts the checkout's smoke results when the README's first
command has just made them from the same sources), then checks that every figure and both datasets exist, with the
expected dimensions and no NaN; that every mechanism ran (links on every
fibre, both subnetworks, steric contacts); that every netCDF output is CF
(``Conventions``, every ``units`` parsed by cf-units, i.e. UDUNITS-2); that
the collected datasets describe their runs; that every log says something;
that the README's report command works on the results; and that touching one
figure's plotting module reruns only that figure, touching the analysis code
only the analysis and what follows.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

pytest.importorskip("snakemake")

REPO = Path(__file__).resolve().parents[2]
FIGURES = [str(n) for n in range(2, 12)] + ["lissajous_mechanism", "normal"]
OUT = Path("results") / "smoke"


def _run(workdir, *args, timeout=900):
    env = dict(os.environ)
    # the rules call the `fibrenet` console script of this interpreter
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env.setdefault("NUMBA_CACHE_DIR", str(workdir / ".numba_cache"))
    return subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=workdir, env=env,
                          capture_output=True, text=True, timeout=timeout)


def _planned(res):
    table = res.stdout.split("Job stats:")[1]
    return {m[1] for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M)} - {"total"}


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    if shutil.which("fibrenet", path=str(Path(sys.executable).parent)) is None:
        pytest.skip("the fibrenet console script is not installed for this interpreter")
    d = tmp_path_factory.mktemp("smoke")
    for name in ["Snakefile", "workflow", "config", "profiles"]:
        src = REPO / name
        (shutil.copytree if src.is_dir() else shutil.copy2)(src, d / name)
    for name in ["figures"]:
        shutil.copytree(REPO / "src" / "fibrenet" / name, d / "src" / "fibrenet" / name)
    for name in ["analysis/collect.py", "analysis/rheology.py", "analysis/signatures.py",
                 "analysis/series.py", "analysis/analyse.py", "analysis/design.py",
                 "analysis/variance.py", "analysis/findings.py", "units.py"]:
        (d / "src" / "fibrenet" / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / "src" / "fibrenet" / name, d / "src" / "fibrenet" / name)
    _adopt_fresh_smoke_results(d)
    res = _run(d, "--cores", "2", "--configfile", "config/smoke.yaml")
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    return d


def _adopt_fresh_smoke_results(d):
    """Start from the checkout's own smoke results if they are newer than every
    source, workflow and config file (the README's first command has just made
    them, as in CI): copied with their logs and Snakemake's records, the run
    in ``d`` then has nothing left to do, or redoes only what is out of date.
    Anything older, or incomplete, and the run in ``d`` starts from scratch."""
    outputs = [REPO / OUT / "analysis.nc", REPO / OUT / "runs.nc",
               *(REPO / OUT / "figures" / f"fig{n}.png" for n in FIGURES)]
    metadata = REPO / ".snakemake" / "metadata"
    if not all(p.exists() for p in outputs) or not metadata.is_dir():
        return
    sources = [p for top in ("src", "workflow", "config") for p in (REPO / top).rglob("*")
               if p.is_file() and "__pycache__" not in p.parts]
    sources += [REPO / "Snakefile"]
    if min(p.stat().st_mtime for p in outputs) <= max(p.stat().st_mtime for p in sources):
        return
    shutil.copytree(REPO / OUT, d / OUT)
    shutil.copytree(REPO / "logs" / "smoke", d / "logs" / "smoke")
    shutil.copytree(metadata, d / ".snakemake" / "metadata")


def test_smoke_workflow_produces_every_figure_and_dataset(smoke):
    out = smoke / OUT
    for name in FIGURES:
        for ext in ("png", "pdf"):
            f = out / "figures" / f"fig{name}.{ext}"
            assert f.exists() and f.stat().st_size > 1000, f
    assert not (smoke / "results" / "runs.nc").exists(), "smoke data outside results/smoke"
    with xr.open_dataset(out / "runs.nc") as runs:
        assert dict(runs.shear_stress.sizes) == {"variant": 5, "amplitude": 2, "direction": 3,
                                                 "seed": 1, "time": 200}
        assert not np.isnan(runs.shear_stress.values).any()
        assert not np.isnan(runs.stress.values).any()
    with xr.open_dataset(out / "analysis.nc") as an:
        assert an.sizes["variant"] == 7 and an.sizes["mode"] == 11
        for name in ("a_n", "b_n", "G1_storage", "G1_loss", "I3_I1", "N1"):
            assert not np.isnan(an[name].values).any(), name
    assert (out / "metrics.csv").exists() and (out / "config.yaml").exists()
    findings = pd.read_csv(out / "matrix_findings.csv", index_col="label")
    assert list(findings.index) == ["matrix"] and findings.loc["matrix", "evaluated"] >= 8
    per_run = pd.read_csv(out / "matrix_findings_per_run.csv")
    # 3 single and 2 double networks x 3 directions at 5% strain
    assert (per_run.finding == "linear_at_5pc").sum() == 15


def test_smoke_exercises_links_sterics_and_both_subnetworks(smoke):
    from fibrenet.networks.network import Network

    net = Network.load(smoke / OUT / "networks" / "seed1.nc")
    per_fibre = np.bincount(np.asarray(net.link_fibres).ravel(), minlength=net.n_fibres)
    assert per_fibre.min() >= 1, per_fibre
    assert np.bincount(np.asarray(net.groups)).tolist() == [6, 6]
    with xr.open_dataset(smoke / OUT / "runs.nc") as runs:
        by_mech = np.abs(runs.stress).max(("variant", "amplitude", "direction", "seed", "time",
                                          "i", "j"))
        # every mechanism stresses both subnetworks somewhere in the matrix
        for mech in ("constraint", "bending", "crosslink", "steric"):
            assert (by_mech.sel(mechanism=mech) > 0).all(), mech
        assert (runs.sterics == 1).all()


def test_every_netcdf_output_is_cf(smoke):
    cf_units = pytest.importorskip("cf_units")
    from fibrenet.units import SCALES

    files = sorted((smoke / OUT).rglob("*.nc"))
    assert len(files) == 33  # network, 30 runs, runs.nc, analysis.nc
    checked = 0
    for path in files:
        with xr.open_dataset(path, decode_times=False) as ds:
            assert ds.attrs.get("Conventions") == "CF-1.8", path
            for name, var in list(ds.variables.items()):
                if "units" in var.attrs:
                    unit = var.attrs["units"]
                    cf_units.Unit(unit)  # raises ValueError if not UDUNITS-2
                    # "l" would parse (as litres): a model unit must be a *_scale
                    assert unit not in SCALES, (path, name, unit)
                    checked += 1
    assert checked >= 7 * 30  # time, strain, strain_rate, 3 stresses, positions per run


def test_collected_datasets_describe_their_runs(smoke):
    out = smoke / OUT
    with xr.open_dataset(out / "runs.nc") as runs:
        assert (runs.run_id != "").all() and runs.run_id.to_series().is_unique
        assert runs.ei.sel(variant="double_10_2").values.tolist() == [6.557, 1.311]
        assert (runs.dt == 0.01).all() and (runs.time_scheme == "bdf2").all()
        assert (runs.n_tangent == 8).all()
        assert "dependencies" in runs.attrs and "numba" in runs.attrs["dependencies"]
    table = pd.read_csv(out / "metrics.csv")
    assert len(table) == 7 * 2 * 3
    assert table["kind"].value_counts().to_dict() == {"run": 30, "hypothesised": 12}
    for column in ("run_id", "variant", "amplitude", "direction", "seed", "ei_0", "ei_1",
                   "dt [1/f]", "time_scheme", "n_tangent", "run_git_revision",
                   "G1_storage [mu f]", "eta_M [mu]", "I3_I1"):
        assert column in table.columns, column
    assert table.run_id.is_unique


def test_every_log_says_what_its_rule_did(smoke):
    logs = sorted((smoke / "logs" / "smoke").rglob("*.log"))
    assert len(logs) >= 45
    empty = [str(p.relative_to(smoke)) for p in logs if p.stat().st_size == 0]
    assert not empty, empty
    net_log = (smoke / "logs" / "smoke" / "networks" / "seed1.log").read_text()
    assert "12 fibres" in net_log and "links" in net_log
    assert "collected 30 runs" in (smoke / "logs" / "smoke" / "collect.log").read_text()
    assert "wrote" in (smoke / "logs" / "smoke" / "figures" / "fig5.log").read_text()


def test_readme_report_command(smoke):
    """workflow/README.md's report command, as written, on the smoke results."""
    text = (REPO / "workflow" / "README.md").read_text()
    line = next(m[1] for m in re.finditer(r"^(snakemake --report .*?)(\s+#.*)?$", text, re.M))
    res = _run(smoke, *line.split()[1:])
    assert res.returncode == 0, res.stderr[-3000:]
    html = (smoke / "report.html").read_text(errors="replace")
    assert "fig5.png" in html


def test_force_one_figure_reruns_only_that_figure(smoke):
    res = _run(smoke, "-n", "--quiet", "rules", "--configfile", "config/smoke.yaml",
               "--force", str(OUT / "figures" / "fig5.png"))
    assert res.returncode == 0, res.stderr
    assert _planned(res) == {"figure_5"}, res.stdout


def test_touching_one_figure_module_reruns_only_that_figure(smoke):
    module = smoke / "src" / "fibrenet" / "figures" / "fig7.py"
    module.write_text(module.read_text() + "\n# touched\n")
    res = _run(smoke, "-n", "--quiet", "rules", "--configfile", "config/smoke.yaml")
    assert res.returncode == 0, res.stderr
    assert _planned(res) - {"all"} == {"figure_7"}, res.stdout


def test_touching_the_analysis_code_reruns_the_analysis(smoke):
    module = smoke / "src" / "fibrenet" / "analysis" / "rheology.py"
    module.write_text(module.read_text() + "\n# touched\n")
    res = _run(smoke, "-n", "--quiet", "rules", "--configfile", "config/smoke.yaml")
    assert res.returncode == 0, res.stderr
    planned = _planned(res) - {"all"}
    assert "analyse" in planned and "collect" not in planned and "shear" not in planned
