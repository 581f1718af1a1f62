"""Time-step study of the shear run with implicit sterics (BDF2, implicit links).

Runs ``fibrenet.runs.shear.run_shear`` on one network file at every ``--dts`` value
and both amplitudes, with the workflow's settings (EI = 6.557, K_c = 800,
BDF2, implicit links and contacts, sterics eps0 = ``--eps0`` after a
zero-strain relaxation of ``--relax-time``), and prints G'_1, G''_1 and I3/I1
over the last ``--analyse`` of ``--cycles`` cycles, each relative to the
smallest dt (the reference).  A period must hold a whole number of steps, so
3e-3 (333.3 steps) is replaced by 1/320 = 3.125e-3; each run samples at the
most samples per cycle up to 100 that its dt divides (80 at 3.125e-3, 50 at
4e-3).  Run files are kept in ``--workdir`` and reused
(a finished run is read, an interrupted one resumes from its checkpoint).

    NUMBA_NUM_THREADS=1 python benchmarks/steric_dt_study.py NETWORK.nc --workdir DIR
"""

from __future__ import annotations

import argparse
from pathlib import Path

import xarray as xr

from fibrenet.analysis.rheology import fourier_coefficients, laos_metrics
from fibrenet.runs.shear import ShearConfig, run_shear


def moduli(ds, amplitude, n_cycles):
    t = ds.time.values
    s = ds.shear_stress.values
    fc = fourier_coefficients(t, s, amplitude, 1.0, n_cycles, n_modes=5)
    m = laos_metrics(t, s, amplitude, 1.0, n_cycles)
    return fc.b[1], fc.a[1], float(m.I3_I1)


def samples_per_cycle(dt, most=100):
    """The largest S <= most with 1/S a whole number of steps dt."""
    steps = 1.0 / dt
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise SystemExit(f"dt = {dt:g}: a period is not a whole number of steps")
    return max(s for s in range(1, most + 1) if round(steps) % s == 0)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("network")
    p.add_argument("--workdir", required=True)
    p.add_argument("--dts", type=float, nargs="+", default=[5e-4, 1e-3, 2e-3, 3.125e-3, 4e-3])
    p.add_argument("--amplitudes", type=float, nargs="+", default=[0.05, 1.0])
    p.add_argument("--cycles", type=float, default=5.0)
    p.add_argument("--analyse", type=int, default=3)
    p.add_argument("--eps0", type=float, default=10.0)
    p.add_argument("--relax-time", type=float, default=0.1)
    p.add_argument("--relax-ramp", type=float, default=0.5)
    p.add_argument("--linearise", choices=["current", "predicted"], default="current",
                   help="where the implicit contacts are linearised (ShearConfig.steric_linearise)")
    args = p.parse_args()
    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    dts = sorted(args.dts)
    print("| gamma_0 | dt | G'_1 | rel. to ref | G''_1 | rel. to ref | I3/I1 | rel. to ref |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for amp in args.amplitudes:
        rows = []
        for dt in dts:
            tag = "" if args.linearise == "current" else f"_{args.linearise}"
            out = work / f"gamma{amp:g}_dt{dt:g}{tag}.nc"
            if not out.exists():
                cfg = ShearConfig(bending_stiffness=[6.557], amplitude=amp, cycles=args.cycles,
                                  dt=dt, samples_per_cycle=samples_per_cycle(dt), crosslink_stiffness=800.0,
                                  sterics=True, steric_eps0=args.eps0,
                                  relax_time=args.relax_time, relax_ramp=args.relax_ramp,
                                  steric_linearise=args.linearise, link_scheme="implicit",
                                  time_scheme="bdf2")
                run_shear(args.network, out, cfg, checkpoint_interval=120.0)
            with xr.open_dataset(out) as ds:
                rows.append((dt, *moduli(ds.load(), amp, args.analyse)))
        ref = rows[0]
        for dt, g1, g2, i31 in rows:
            print(f"| {amp:g} | {dt:g} | {g1:.2f} | {g1 / ref[1] - 1:+.2e} | {g2:.3f} | "
                  f"{g2 / ref[2] - 1:+.2e} | {i31:.4f} | {i31 / ref[3] - 1:+.2e} |", flush=True)


if __name__ == "__main__":
    main()
