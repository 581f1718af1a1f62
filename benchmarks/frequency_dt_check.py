"""Time-step check of the frequency sweep: is ``steps_per_cycle`` enough at
both ends of the frequency range?

The sweep (config key ``frequency_sweep``) runs every frequency f with
dt = 1/(f * steps_per_cycle). At low f the time step is long in absolute
terms (dt = 0.02 / f_ref at f = 0.1 with 500 steps), and the stiff
cross-link and bending modes relax within one step; at high f it is short
but the strain rate is large. This script shears one network at the lowest
and highest frequency (default 0.1 and 10) with steps_per_cycle = 500 and
1000, every other option from the config's ``shear`` section, analyses each
run with ``fibrenet.analysis.frequency.frequency_sweep`` (last ``analysed_cycles``
cycles) and prints G'_1, G''_1 and their relative change from 500 to 1000
steps per cycle, as a Markdown table.

Run from the repository root on the matrix's network (about 2 x 2 x 2 runs of
5 cycles, 30 000 time steps in all at the defaults):

    NUMBA_NUM_THREADS=1 python benchmarks/frequency_dt_check.py \\
        --network results/networks/seed1.nc --workdir dtcheck

Options: ``--frequencies``, ``--steps``, ``--amplitudes``, ``--cycles``,
``--analysed-cycles``, ``--variant`` (defaults from ``frequency_sweep`` in
``--config``, default config/config.yaml). A smoke check on a tiny network:

    fibrenet random-network --n-fibres 12 --n-tangent 6 --seed 1 --out tiny.nc
    python benchmarks/frequency_dt_check.py --network tiny.nc --cycles 0.05

(runs shorter than ``analysed_cycles`` full cycles are written but not
analysed; the table then says so). Run files already in ``--workdir``
(``steps{S}_f{f}_gamma{a}.nc``) are reused, not rerun.
"""

from __future__ import annotations

import argparse
import logging
import tempfile
from pathlib import Path

import numpy as np
import yaml

from fibrenet.analysis.frequency import frequency_sweep
from fibrenet.runs.shear import ShearConfig, run_shear


def shear_config(sh: dict, ei, amplitude, direction, frequency, cycles, steps) -> ShearConfig:
    """ShearConfig of one run: the config's ``shear`` settings (the defaults of
    the workflow's ``shear_options``), the sweep's cycles and dt = 1/(f steps)."""
    return ShearConfig(
        bending_stiffness=list(ei), amplitude=amplitude, direction=direction,
        frequency=frequency, cycles=cycles, dt=1.0 / (frequency * steps),
        samples_per_cycle=int(sh.get("samples_per_cycle", 100)),
        crosslink_stiffness=float(sh.get("crosslink_stiffness", 800.0)),
        finite_part=sh.get("mobility", "sbt") == "sbt",
        sterics=bool(sh.get("sterics", True)), steric_eps0=float(sh.get("steric_eps0", 1.0)),
        steric_scheme=sh.get("steric_scheme", "implicit"),
        relax_time=float(sh.get("relax_time", 0.0)),
        link_scheme=sh.get("link_scheme", "implicit"),
        time_scheme=sh.get("time_scheme", "backward_euler"),
        theta=float(sh.get("theta", 0.5)))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--network", required=True, help="network file (fibrenet generate)")
    p.add_argument("--config", default="config/config.yaml")
    p.add_argument("--variant", default=None)
    p.add_argument("--direction", default=None)
    p.add_argument("--frequencies", type=float, nargs="+", default=[0.1, 10.0])
    p.add_argument("--steps", type=int, nargs="+", default=[500, 1000],
                   help="steps per cycle (the first is the reference of the differences)")
    p.add_argument("--amplitudes", type=float, nargs="+", default=None)
    p.add_argument("--cycles", type=float, default=None)
    p.add_argument("--analysed-cycles", type=int, default=None)
    p.add_argument("--workdir", default=None)
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    with open(args.config) as fh:
        config = yaml.safe_load(fh)
    fs = config.get("frequency_sweep", {})
    variant = args.variant or fs.get("variant", "single_lp10")
    direction = args.direction or fs.get("direction", "x")
    amplitudes = args.amplitudes or fs.get("amplitudes", [0.05, 1.0])
    cycles = args.cycles if args.cycles is not None else float(fs.get("cycles", 5))
    analysed = args.analysed_cycles or int(fs.get("analysed_cycles", 3))
    ei = config["variants"][variant]["ei"]
    work = Path(args.workdir or tempfile.mkdtemp(prefix="frequency_dt"))
    work.mkdir(parents=True, exist_ok=True)

    files = {}
    for steps in args.steps:
        for f in args.frequencies:
            for a in amplitudes:
                out = work / f"steps{steps}_f{f:g}_gamma{a:g}.nc"
                if out.exists():
                    print(f"# reusing {out}")
                else:
                    cfg = shear_config(config["shear"], ei, a, direction, f, cycles, steps)
                    run_shear(args.network, out, cfg, labels={"variant": variant})
                files.setdefault(steps, []).append(out)

    print(f"# {variant}, flow {direction}, network {args.network}, {cycles:g} cycles, "
          f"last {analysed} analysed; relative changes against {args.steps[0]} steps/cycle")
    if cycles < analysed:
        print(f"runs of {cycles:g} cycles hold fewer than {analysed} full cycles: written to "
              f"{work}, not analysed")
        return
    sweeps = {s: frequency_sweep(paths, n_cycles=analysed) for s, paths in files.items()}
    ref = sweeps[args.steps[0]]
    print("| f | gamma_0 | steps/cycle | dt | G'_1 | G''_1 | rel. change G'_1 | "
          "rel. change G''_1 |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for f in args.frequencies:
        for a in amplitudes:
            r0 = ref.sel(frequency=f, amplitude=a)
            for steps in args.steps:
                r = sweeps[steps].sel(frequency=f, amplitude=a)
                g1, g2 = float(r.G1_storage), float(r.G1_loss)
                d1 = (g1 - float(r0.G1_storage)) / abs(float(r0.G1_storage))
                d2 = (g2 - float(r0.G1_loss)) / abs(float(r0.G1_loss))
                changes = ("-", "-") if steps == args.steps[0] else (f"{d1:.2e}", f"{d2:.2e}")
                print(f"| {f:g} | {a:g} | {steps} | {float(r.dt):.3g} | {g1:.6g} | {g2:.6g} | "
                      f"{changes[0]} | {changes[1]} |")
    if not all(np.isfinite(s.G1_storage).all() for s in sweeps.values()):
        print("some runs gave no finite moduli")


if __name__ == "__main__":
    main()
