"""Compare two workflow result folders: every numeric variable of every netCDF
file and every numeric column of metrics.csv, to 1e-12 of its largest
magnitude.  Usage: python compare_results.py REFERENCE OTHER"""

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

TOL = 1e-12


def relative_difference(x, y, where):
    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.shape != y.shape or not np.array_equal(np.isnan(x), np.isnan(y)):
        sys.exit(f"{where}: shapes or NaN patterns differ")
    if not np.isfinite(x).any():
        return 0.0
    scale = np.nanmax(np.abs(x))
    diff = np.nanmax(np.abs(x - y))
    return diff / scale if scale > 0 else diff


def main(reference, other):
    reference, other = Path(reference), Path(other)
    files = sorted(p.relative_to(reference) for p in reference.rglob("*.nc"))
    if not files:
        sys.exit(f"no netCDF files under {reference}")
    worst, n_vars = 0.0, 0
    for rel in files:
        with xr.open_dataset(reference / rel) as a, xr.open_dataset(other / rel) as b:
            for name, var in a.data_vars.items():
                if var.dtype.kind not in "fiub":
                    continue
                err = relative_difference(var.values, b[name].values, f"{rel}:{name}")
                n_vars += 1
                worst = max(worst, err)
                if err > TOL:
                    sys.exit(f"{rel}:{name}: the results differ by {err:.3g} (relative)")
    ca = pd.read_csv(reference / "metrics.csv", comment="#")
    cb = pd.read_csv(other / "metrics.csv", comment="#")
    if list(ca.columns) != list(cb.columns) or len(ca) != len(cb):
        sys.exit("metrics.csv: columns or rows differ")
    for col in ca.select_dtypes("number").columns:
        err = relative_difference(ca[col], cb[col], f"metrics.csv:{col}")
        worst = max(worst, err)
        if err > TOL:
            sys.exit(f"metrics.csv:{col}: the results differ by {err:.3g} (relative)")
    print(f"compare_results: {len(files)} netCDF files ({n_vars} variables) and metrics.csv "
          f"agree; largest relative difference {worst:.3g}")


if __name__ == "__main__":
    main(*sys.argv[1:])
