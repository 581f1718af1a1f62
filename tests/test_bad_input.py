"""Bad-input battery: every wrong argument, network file or API call is refused
with a one-line message naming the problem and a documented exit status, no
existing file changes (hashes before and after), and no partial or temporary
file is left behind."""

from __future__ import annotations

import hashlib
import shutil
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import fibrenet
from fibrenet import cli
from fibrenet.networks.random import random_network

N_TANGENT = 8


@pytest.fixture(scope="module")
def net_file(tmp_path_factory):
    """A valid 12-fibre network (two subnetworks, links) shared by the cases."""
    folder = tmp_path_factory.mktemp("battery_src")
    net = random_network(12, box=1.5, n_tangent=N_TANGENT, seed=3, link_cutoff=0.3)
    assert net.n_links > 0 and set(net.groups.tolist()) == {0, 1}
    path = folder / "net.nc"
    net.save(path)
    return path


def _network_variant(src: Path, dst: Path, edit) -> None:
    """Write a copy of the network file with ``edit(ds)`` applied (raw netCDF,
    bypassing the Network checks, as a hand-edited or foreign file would)."""
    with xr.open_dataset(src, engine="netcdf4") as ds:
        ds = ds.load()
    ds = edit(ds)
    for v in ds.variables.values():
        v.encoding = {}
    ds.to_netcdf(dst, engine="netcdf4")


def _set_var(name, fn):
    def edit(ds):
        v = ds[name]
        ds[name] = (v.dims, fn(v.values.copy()), v.attrs)
        return ds
    return edit


def _drop_var(name):
    return lambda ds: ds.drop_vars(name)


def _set_attr(name, value):
    def edit(ds):
        if value is None:
            del ds.attrs[name]
        else:
            ds.attrs[name] = value
        return ds
    return edit


def _duplicate_first_link(ds):
    return xr.concat([ds.isel(link=[0]), ds], dim="link", data_vars="minimal",
                     coords="minimal", compat="override")


def _nan_position(a):
    a[0, 0, 0] = np.nan
    return a


def _set_first(value, col=None):
    def fn(a):
        if col is None:
            a[0] = value
        else:
            a[0, col] = value
        return a
    return fn


def _stretch_fibre(a):
    mid = a[0].mean(axis=0)
    a[0] = mid + 1.1 * (a[0] - mid)
    return a


#: network-file variants: (id, edit, message pattern)
NETWORK_CASES = [
    ("text_file", "text", "not a readable netCDF"),
    ("empty_file", "empty", "not a readable netCDF"),
    ("truncated", "truncated", "not a readable netCDF|could not be read"),
    ("missing_positions", _drop_var("positions"), "positions: missing variable"),
    ("missing_link_shifts", _drop_var("link_shifts"), "link_shifts: missing variable"),
    ("missing_groups", _drop_var("groups"), "groups: missing variable"),
    ("missing_box", _set_attr("box", None), "box: missing global attribute"),
    ("wrong_format", _set_attr("format", "something-else"), "format: expected"),
    ("wrong_version", _set_attr("format_version", 7), "format_version"),
    ("nan_position", _set_var("positions", _nan_position), "not finite"),
    ("float_groups", _set_var("groups", lambda a: a.astype(float) + 0.5), "groups must hold"),
    ("fibre_out_of_range", _set_var("link_fibres", _set_first(99, 0)), "names a fibre outside"),
    ("self_link", _set_var("link_fibres", lambda a: (a.__setitem__((0, 1), a[0, 0]), a)[1]),
     "joins fibre .* to itself"),
    ("site_out_of_range", _set_var("link_sites", _set_first(5, 1)), "binding site outside"),
    ("negative_rest_length", _set_var("rest_lengths", _set_first(-0.1)), "rest_lengths"),
    ("nan_rest_length", _set_var("rest_lengths", _set_first(np.nan)), "rest_lengths"),
    ("huge_link_shift", _set_var("link_shifts", _set_first(1_000_000, 0)),
     "not shorter than box/2"),
    ("small_box", _set_attr("box", 0.2), "smaller than the fibre length"),
    ("negative_box", _set_attr("box", -1.5), "box must be positive"),
    ("duplicate_link", _duplicate_first_link, "join the same two sites"),
    ("not_unit_speed", _set_var("positions", _stretch_fibre), "not inextensible"),
    ("wrong_n_tangent", _set_attr("n_tangent", 12), "positions must have shape"),
    ("strained", _set_attr("strain", 0.3), "strain"),
    ("zero_fibres", lambda ds: ds.isel(fibre=slice(0, 0), link=slice(0, 0)), "no fibres"),
]


def _hashes(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.iterdir()) if p.is_file()}


def _run_cli(argv, capsys):
    """Run ``fibrenet argv`` in-process: (exit status, last stderr line, all stderr)."""
    try:
        code = cli.main(argv)
    except SystemExit as exc:          # argparse's own usage errors
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    return code, (err[-1] if err else ""), err


def _assert_refused(folder, before, code, line, expect_code, pattern):
    import re

    assert code == expect_code, line
    assert re.search(pattern, line), line
    after = _hashes(folder)
    assert after == before, "an existing file changed or a new file appeared"
    assert not [p for p in folder.iterdir() if p.name.endswith(".tmp")]


@pytest.fixture
def workdir(tmp_path, net_file):
    """A folder with the network, an existing output, an existing checkpoint-looking
    file of someone else, a text file and a pickled .npz."""
    shutil.copy(net_file, tmp_path / "net.nc")
    (tmp_path / "existing.nc").write_bytes(b"precious results")
    np.savez(tmp_path / "other.npz", data=np.arange(3))
    np.save(tmp_path / "pickled.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    shutil.move(tmp_path / "pickled.npy", tmp_path / "pickled.npz")
    (tmp_path / "notes.txt").write_text("not a network\n")
    (tmp_path / "sub").mkdir()
    return tmp_path


BASE = ["--amplitude", "0.05", "--cycles", "0.05", "--dt", "0.005", "--link-scheme", "implicit",
        "--time-scheme", "bdf2"]

#: shear command lines: (id, extra args (format with the folder), exit status, pattern)
SHEAR_CASES = [
    ("amplitude_zero", ["--amplitude", "0"], 2, "amplitude"),
    ("amplitude_negative", ["--amplitude", "-1"], 2, "amplitude"),
    ("amplitude_nan", ["--amplitude", "nan"], 2, "amplitude"),
    ("amplitude_inf", ["--amplitude", "inf"], 2, "amplitude"),
    ("amplitude_text", ["--amplitude", "big"], 2, "amplitude"),
    ("dt_zero", ["--dt", "0"], 2, "dt"),
    ("dt_negative", ["--dt", "-1e-3"], 2, "dt"),
    ("dt_not_dividing", ["--dt", "0.003"], 2, "dt .* must divide"),
    ("cycles_zero", ["--cycles", "0"], 2, "cycles"),
    ("cycles_no_sample", ["--cycles", "0.001"], 2, "fewer than one stress sample"),
    ("cycles_huge", ["--cycles", "1e12"], 2, "memory"),
    ("frequency_zero", ["--frequency", "0"], 2, "frequency"),
    ("samples_zero", ["--samples-per-cycle", "0"], 2, "samples_per_cycle"),
    ("checkpoint_interval_nan", ["--checkpoint-interval", "nan"], 2, "checkpoint_interval"),
    ("checkpoint_interval_zero", ["--checkpoint-interval", "0"], 2, "checkpoint_interval"),
    ("checkpoint_interval_negative", ["--checkpoint-interval", "-5"], 2,
     "checkpoint_interval"),
    ("ei_too_many", ["--ei", "1", "2", "3"], 2, "bending_stiffness: 3 values"),
    ("ei_negative", ["--ei", "-1"], 2, "bending_stiffness"),
    ("ei_nan", ["--ei", "nan"], 2, "bending_stiffness"),
    ("crosslink_negative", ["--crosslink-stiffness", "-1"], 2, "crosslink_stiffness"),
    ("crosslink_nan", ["--crosslink-stiffness", "nan"], 2, "crosslink_stiffness"),
    ("direction_w", ["--direction", "w"], 2, "direction"),
    ("time_scheme_rk4", ["--time-scheme", "rk4"], 2, "time-scheme"),
    ("mobility_foo", ["--mobility", "foo"], 2, "mobility"),
    ("theta_small", ["--theta", "0.3"], 2, "theta"),
    ("theta_one", ["--theta", "1.0"], 2, "theta"),
    ("theta_with_bdf2", ["--theta", "0.6"], 2, "theta .0.6. has no effect with time_scheme bdf2"),
    ("rtol_zero", ["--solver-rtol", "0"], 2, "solver_rtol"),
    ("rtol_two", ["--solver-rtol", "2"], 2, "solver_rtol"),
    ("steric_eps0_negative", ["--sterics", "--steric-eps0", "-1"], 2, "steric_eps0"),
    ("steric_delta_zero", ["--sterics", "--steric-delta", "0"], 2, "delta"),
    ("relax_negative", ["--relax-time", "-1"], 2, "relax_time"),
    ("relax_ramp_above_one", ["--relax-time", "0.1", "--relax-ramp", "1.5"], 2, "relax_ramp"),
    ("relax_ramp_nan", ["--relax-time", "0.1", "--relax-ramp", "nan"], 2, "relax_ramp"),
    ("delta_negative", ["--delta", "-0.1"], 2, "delta"),
    # options that act only with a switch, given without it (they would be
    # ignored), also at their default value and abbreviated
    ("hydro_tol_without_hydrodynamics", ["--hydro-tol", "1e-4"], 2,
     "--hydro-tol has no effect without --hydrodynamics"),
    ("hydro_abbreviated_without_hydrodynamics", ["--hydro-t", "1e-3", "--no-hydro-relax"], 2,
     "--hydro-tol, --hydro-relax have no effect without --hydrodynamics"),
    ("steric_linearise_without_sterics", ["--steric-linearise", "predicted"], 2,
     "--steric-linearise has no effect without --sterics"),
    ("steric_eps0_default_without_sterics", ["--no-sterics", "--steric-eps0", "1.0"], 2,
     "--steric-eps0 has no effect without --sterics"),
    ("solver_rtol_without_pcg", ["--link-scheme", "explicit", "--solver-rtol", "1e-6"], 2,
     "--solver-rtol has no effect without --link-scheme implicit or --sterics"),
    ("relax_dt_without_relax_time", ["--relax-dt", "5e-4"], 2,
     "--relax-dt has no effect without a --relax-time above 0"),
    ("relax_ramp_without_relax_time", ["--relax-ramp", "0.5", "--relax-time", "0"], 2,
     "--relax-ramp has no effect without a --relax-time above 0"),
    ("out_is_network", ["--out", "{d}/net.nc"], 2, "same file as the input network"),
    ("out_missing_folder", ["--out", "{d}/nope/run.nc"], 2, "folder .* does not exist"),
    ("out_is_folder", ["--out", "{d}/sub"], 2, "is a folder"),
    ("checkpoint_is_network", ["--checkpoint", "{d}/net.nc"], 2, "same file as the input"),
    ("checkpoint_is_out", ["--checkpoint", "{d}/run.nc"], 2, "same file as the input out"),
    ("checkpoint_missing_folder", ["--checkpoint", "{d}/nope/c.npz"], 2,
     "folder .* does not exist"),
    ("checkpoint_foreign_npz", ["--checkpoint", "{d}/other.npz"], 2,
     "not a fibrenet shear checkpoint"),
    ("checkpoint_pickled", ["--checkpoint", "{d}/pickled.npz"], 2, "not a readable fibrenet"),
    ("checkpoint_text", ["--checkpoint", "{d}/notes.txt"], 2, "not a readable fibrenet"),
    ("network_missing", ["NETWORK={d}/absent.nc"], 2, "no network file"),
    ("network_is_text", ["NETWORK={d}/notes.txt"], 2, "not a readable netCDF"),
]


@pytest.mark.parametrize("case", SHEAR_CASES, ids=[c[0] for c in SHEAR_CASES])
def test_shear_refuses_bad_arguments(case, workdir, capsys):
    name, extra, expect, pattern = case
    extra = [a.format(d=workdir) for a in extra]
    network = str(workdir / "net.nc")
    for a in list(extra):
        if a.startswith("NETWORK="):
            network = a.split("=", 1)[1]
            extra.remove(a)
    out = ["--out", str(workdir / "run.nc")] if "--out" not in extra else []
    before = _hashes(workdir)
    code, line, _ = _run_cli(["shear", network, *BASE, *out, *extra], capsys)
    _assert_refused(workdir, before, code, line, expect, pattern)


@pytest.mark.parametrize("case", NETWORK_CASES, ids=[c[0] for c in NETWORK_CASES])
def test_shear_refuses_bad_network_files(case, workdir, net_file, capsys):
    name, edit, pattern = case
    bad = workdir / "bad.nc"
    if edit == "text":
        bad.write_text("positions = 1, 2, 3\n")
    elif edit == "empty":
        bad.write_bytes(b"")
    elif edit == "truncated":
        data = net_file.read_bytes()
        bad.write_bytes(data[: len(data) // 2])
    else:
        _network_variant(net_file, bad, edit)
    before = _hashes(workdir)
    code, line, _ = _run_cli(["shear", str(bad), *BASE, "--out", str(workdir / "existing.nc")],
                             capsys)
    _assert_refused(workdir, before, code, line, 2, pattern)


OTHER_CASES = [
    ("collect_out_is_run", ["collect", "{d}/net.nc", "--out", "{d}/net.nc"], 2, "same file"),
    ("collect_missing_folder", ["collect", "{d}/net.nc", "--out", "{d}/no/r.nc"], 2,
     "does not exist"),
    ("analyse_out_is_runs", ["analyse", "{d}/existing.nc", "--out", "{d}/existing.nc"], 2,
     "same file"),
    ("analyse_csv_is_out", ["analyse", "{d}/existing.nc", "--out", "{d}/a.nc",
                            "--csv", "{d}/a.nc"], 2, "same file"),
    ("figure_out_is_analysis", ["figure", "5", "--runs", "{d}/existing.nc", "--analysis",
                                "{d}/net.nc", "--out", "{d}/net.nc"], 2, "same file"),
    # inputs that are missing, not netCDF, damaged, or another command's output
    ("collect_missing_run", ["collect", "{d}/absent.nc", "--out", "{d}/r.nc"], 2,
     "runs: .*absent.nc' does not exist"),
    ("collect_text_run", ["collect", "{d}/notes.txt", "--out", "{d}/r.nc"], 2,
     "runs: .*notes.txt' is not a readable netCDF"),
    ("collect_damaged_run", ["collect", "{d}/existing.nc", "--out", "{d}/r.nc"], 2,
     "runs: .*existing.nc' is not a readable netCDF"),
    ("collect_network", ["collect", "{d}/net.nc", "--out", "{d}/r.nc"], 2,
     "lacks attribute"),
    ("analyse_text", ["analyse", "{d}/notes.txt", "--out", "{d}/a.nc"], 2,
     "runs: .* is not a readable netCDF"),
    ("analyse_folder", ["analyse", "{d}/sub", "--out", "{d}/a.nc"], 2, "is a folder"),
    ("analyse_network", ["analyse", "{d}/net.nc", "--out", "{d}/a.nc"], 2,
     "runs: lacks time, shear_stress, stress .*fibrenet collect"),
    ("findings_damaged", ["findings", "{d}/existing.nc", "--out", "{d}/f.csv"], 2,
     "analysis: .* is not a readable netCDF"),
    ("findings_network", ["findings", "{d}/net.nc", "--out", "{d}/f.csv"], 2,
     "fibrenet analyse"),
    ("figure_runs_text", ["figure", "5", "--runs", "{d}/notes.txt", "--analysis",
                          "{d}/net.nc", "--out", "{d}/f.png"], 2,
     "runs: .* is not a readable netCDF"),
    ("figure_runs_network", ["figure", "5", "--runs", "{d}/net.nc", "--analysis",
                             "{d}/net.nc", "--out", "{d}/f.png"], 2,
     "runs: lacks .*fibrenet collect"),
    ("random_network_negative", ["random-network", "--n-fibres", "-1", "--out", "{d}/r.nc"],
     2, "n_fibres"),
    ("random_network_cutoff", ["random-network", "--n-fibres", "4", "--link-cutoff", "1.0",
                               "--out", "{d}/r.nc"], 2, "link_cutoff"),
    ("random_network_out_folder", ["random-network", "--n-fibres", "4", "--out", "{d}/sub"],
     2, "is a folder"),
    ("generate_no_fibres", ["generate", "--seed", "1", "--n-fibres", "0", "--out", "{d}/g.nc"],
     2, "n_fibres"),
    ("generate_dt_zero", ["generate", "--seed", "1", "--dt", "0", "--out", "{d}/g.nc"], 2,
     "dt"),
    ("generate_t_max", ["generate", "--seed", "1", "--t-max", "1", "--t-min", "2",
                        "--out", "{d}/g.nc"], 2, "t_max"),
    ("generate_small_box", ["generate", "--seed", "1", "--box", "0.5", "--out", "{d}/g.nc"],
     2, "box"),
    ("generate_negative_seed", ["generate", "--seed", "-3", "--out", "{d}/g.nc"], 2, "seed"),
    ("generate_missing_folder", ["generate", "--seed", "1", "--out", "{d}/no/g.nc"], 2,
     "does not exist"),
    ("generate_checkpoint_interval", ["generate", "--seed", "1", "--checkpoint-interval",
                                      "nan", "--out", "{d}/g.nc"], 2, "checkpoint_interval"),
    ("generate_checkpoint_foreign", ["generate", "--seed", "1", "--checkpoint",
                                     "{d}/notes.txt", "--out", "{d}/g.nc"], 2,
     "not a fibrenet generate checkpoint"),
    ("generate_width_without_capacity", ["generate", "--seed", "1", "--binding-site-width",
                                         "0.1", "--out", "{d}/g.nc"], 2,
     "--binding-site-width has no effect without --site-model site_capacity"),
    ("generate_cap_with_capacity", ["generate", "--seed", "1", "--site-model", "site_capacity",
                                    "--max-links-per-site", "5", "--out", "{d}/g.nc"], 2,
     "--max-links-per-site has no effect without --site-model one_link_per_pair"),
    ("generate_steric_delta_without_eps0", ["generate", "--seed", "1", "--steric-delta", "0.01",
                                            "--out", "{d}/g.nc"], 2,
     "--steric-delta has no effect without a --steric-eps0 above 0"),
    ("generate_out_is_checkpoint", ["generate", "--seed", "1", "--checkpoint", "{d}/g.nc",
                                    "--out", "{d}/g.nc"], 2, "same file"),
]


@pytest.mark.parametrize("case", OTHER_CASES, ids=[c[0] for c in OTHER_CASES])
def test_other_commands_refuse_bad_arguments(case, workdir, capsys):
    name, argv, expect, pattern = case
    argv = [a.format(d=workdir) for a in argv]
    before = _hashes(workdir)
    code, line, _ = _run_cli(argv, capsys)
    _assert_refused(workdir, before, code, line, expect, pattern)


X2 = fibrenet.straight_fibres([[0, 0, 0], [0.3, 0.5, 0]], [[1, 1, 0], [0, 0.2, 1]],
                              n_tangent=N_TANGENT)

API_CASES = [
    ("dt_negative", dict(dt=-1.0), "dt"),
    ("radius_zero", dict(radius=0.0), "radius"),
    ("volume_nan", dict(volume=float("nan")), "volume"),
    ("ei_shape", dict(bending_stiffness=[1.0, 2.0, 3.0]), "bending_stiffness"),
    ("max_step_displacement", dict(max_step_displacement=0.0), "max_step_displacement"),
    ("flow_type", dict(flow="shear"), "flow"),
    ("links_without_box", dict(links={"fibres": [[0, 1]], "sites": [[0, 0]],
                                      "shifts": [[0, 0, 0]], "rest_lengths": [0.02]}), "box"),
    ("sterics_type", dict(sterics=10.0, box=1.5), "sterics"),
]


@pytest.mark.parametrize("case", API_CASES, ids=[c[0] for c in API_CASES])
def test_simulation_refuses_bad_arguments(case):
    name, kwargs, pattern = case
    args = dict(radius=0.008, bending_stiffness=1.0, dt=1e-3) | kwargs
    with pytest.raises(ValueError, match=pattern):
        fibrenet.Simulation(X2, **args)


def test_options_refuse_bad_values():
    with pytest.raises(ValueError, match="eps0"):
        fibrenet.Sterics(eps0=-1.0)
    with pytest.raises(ValueError, match="delta"):
        fibrenet.Mobility(delta=-1.0)
    with pytest.raises(ValueError, match="positions"):
        fibrenet.Simulation(np.full((1, N_TANGENT + 1, 3), np.nan), radius=0.008,
                            bending_stiffness=1.0, dt=1e-3)


def test_battery_size():
    """The issue's bar: at least 60 bad inputs across CLI, files and API."""
    assert len(SHEAR_CASES) + len(NETWORK_CASES) + len(OTHER_CASES) + len(API_CASES) >= 60


def test_full_disk_at_the_final_write_keeps_the_old_output(workdir, capsys, monkeypatch):
    """A netCDF write failing on a full disk (HDF error, no errno) is reported as an
    output error naming the file and the cause; the previous output is intact and
    no temporary is left."""
    import fibrenet.io as fio

    def fail(self, path, *a, **k):
        Path(path).write_bytes(b"partial")
        raise RuntimeError("NetCDF: HDF error")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", fail)
    monkeypatch.setattr(fio.shutil, "disk_usage",
                        lambda p: shutil._ntuple_diskusage(100, 100, 0))
    before = _hashes(workdir)
    code, line, _ = _run_cli(["shear", str(workdir / "net.nc"), *BASE, "--checkpoint-interval",
                              "inf", "--out", str(workdir / "existing.nc")], capsys)
    assert code == 4, line
    assert "existing.nc" in line and "no space left on device" in line, line
    assert _hashes(workdir) == before
    assert not [p for p in workdir.iterdir() if p.name.endswith(".tmp")]


def test_one_line_per_error_without_traceback(workdir, capsys):
    code, line, err = _run_cli(["shear", str(workdir / "notes.txt"), *BASE, "--out",
                                str(workdir / "run.nc")], capsys)
    assert code == 2
    assert not any("Traceback" in e for e in err)
    assert [e for e in err if e.startswith("fibrenet shear:")] == [line]
