"""CF/UDUNITS-valid units for the model's scaled quantities.

Every quantity is dimensionless in the model: lengths in units of the fibre
length ``l``, times in units of the oscillation period ``1/f``, stresses in
units of ``mu f`` (solvent viscosity times frequency), viscosities in units of
``mu``.  UDUNITS reads ``l`` as litres and has no ``mu``, so a netCDF variable
carries ``units = "1"`` and names its scale in a separate attribute
(``length_scale = "l"``, ``time_scale = "1/f"``, ``rate_scale = "f"``,
``stress_scale = "mu f"``, ``viscosity_scale = "mu"``): the physical value is
the stored number times that scale (docs/formats.md).
"""

from __future__ import annotations

import xarray as xr

__all__ = ["SCALES", "scaled", "to_cf", "unit_label"]

#: model unit -> name of the attribute that states it
SCALES = {"l": "length_scale", "1/f": "time_scale", "f": "rate_scale",
          "mu f": "stress_scale", "mu": "viscosity_scale"}


def scaled(unit: str) -> dict:
    """Attributes of a quantity measured in the model unit ``unit`` ("mu f", "l", ...)."""
    return {"units": "1", SCALES[unit]: unit}


def to_cf(ds: xr.Dataset) -> xr.Dataset:
    """``ds`` with every model-unit ``units`` attribute (variables and coordinates)
    replaced by ``units = "1"`` plus its scale attribute; in place, also returned."""
    for var in list(ds.data_vars.values()) + list(ds.coords.values()):
        unit = var.attrs.get("units")
        if unit in SCALES:
            var.attrs.update(scaled(unit))
    return ds


def unit_label(attrs: dict) -> str:
    """The model unit a variable is measured in ("mu f", "1/f", ...; "" if dimensionless)."""
    for unit, key in SCALES.items():
        if attrs.get(key) == unit:
            return unit
    unit = attrs.get("units", "")
    return "" if unit == "1" else unit
