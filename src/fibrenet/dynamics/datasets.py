"""Names and attributes of the sampled stress series, and the dataset of
`Simulation.advance`.

One place for the variable names, CF attributes and units that every
stress dataset of fibrenet carries (``Simulation.advance`` here, the shear
run files of `fibrenet.runs.shear`, docs/formats.md).  Quantities are
dimensionless in the units of docs/model.md: length l, time 1/f, stress
mu f; the attributes ``length_scale``, ``time_scale``, ``rate_scale`` and
``stress_scale`` name the unit, ``units = "1"`` says the stored number is a
pure number (UDUNITS).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from .. import __version__

__all__ = ["FIBRE_MECHANISMS", "MECHANISMS", "TIME_ATTRS", "STRAIN_ATTRS", "STRAIN_RATE_ATTRS",
           "XYZ", "stress_attrs", "length_attrs", "simulation_dataset"]

#: stress mechanisms every fibre carries (its constraint and bending forces)
FIBRE_MECHANISMS = ("constraint", "bending")
#: mechanisms of a shear run file, in order (absent ones are zero)
MECHANISMS = FIBRE_MECHANISMS + ("crosslink", "steric")
XYZ = ["x", "y", "z"]

TIME_ATTRS = {"long_name": "time at which the step's stress applies (midpoint; end of step "
                           "for bdf2)", "units": "1", "time_scale": "1/f"}
STRAIN_ATTRS = {"long_name": "shear strain g(t)", "units": "1"}
STRAIN_RATE_ATTRS = {"long_name": "shear rate dg/dt", "units": "1", "rate_scale": "f"}


def stress_attrs(long_name: str) -> dict:
    """Attributes of a stress variable (unit mu f)."""
    return {"long_name": long_name, "units": "1", "stress_scale": "mu f"}


def length_attrs(long_name: str) -> dict:
    """Attributes of a length variable (unit: the fibre length l)."""
    return {"long_name": long_name, "units": "1", "length_scale": "l"}


def simulation_dataset(sim, times, strains, stresses) -> xr.Dataset:
    """The dataset `Simulation.advance` returns: ``strain``, ``stress`` (the
    total, time x row x col) and ``stress_by_mechanism`` (time, group,
    mechanism, row, col) in the solver frame (flow x, gradient y), with the
    simulation's parameters as attributes."""
    by_mech = xr.DataArray(
        stresses, dims=("time", "group", "mechanism", "row", "col"),
        coords={"time": times, "group": np.arange(sim.n_groups), "mechanism": list(sim.mechanisms),
                "row": XYZ, "col": XYZ},
        attrs=stress_attrs("network stress by subnetwork and mechanism "
                           "(-1/V sum X F^T; solvent stress excluded)"))
    ds = xr.Dataset(
        {
            "strain": ("time", strains, dict(STRAIN_ATTRS)),
            "stress": (("time", "row", "col"), stresses.sum(axis=(1, 2)),
                       stress_attrs("total network stress")),
            "stress_by_mechanism": by_mech,
        },
        coords={"time": ("time", times, dict(TIME_ATTRS))},
    )
    ds.attrs.update({
        "fibrenet_version": __version__, "n_fibres": sim.n_fibres,
        "n_tangent": sim.n_tangent, "radius": sim.radius, "dt": sim.dt,
        "finite_part": int(sim.mobility.finite_part), "delta": sim.mobility.delta,
        "viscosity": sim.mobility.viscosity, "volume": sim.volume,
        "clamped_mobility_eigenvalues": sim.clamped_total, **sim.flow.attrs(),
    })
    return ds
