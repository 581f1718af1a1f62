"""A cross-linked fibre network: state and netCDF file format.

The file format ("fibrenet-network", version 1) is documented in
``docs/formats.md``.  In short: unwrapped node positions per fibre, a
subnetwork label per fibre, and a link table whose rows carry the integer
periodic image of their second end (deforming coordinates, see
:mod:`fibrenet.core.periodic`).
"""

from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass, field

import numpy as np

from ..core.chebyshev import discretisation
from ..core.links import Links, validate_link_arrays

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "Network"]

FORMAT_NAME = "fibrenet-network"
FORMAT_VERSION = 1

#: global attributes owned by the format (not provenance)
_RESERVED_ATTRS = ("format", "format_version", "box", "length", "radius",
                   "n_tangent", "n_uniform", "strain")

#: variable -> (dims, dtype kind, attrs)
_LENGTH_UNITS = "1"
_LENGTH_COMMENT = ("model length unit, the unit of the global attributes box, "
                   "length and radius (docs/model.md: fibre length l = 1)")
_VARIABLES = {
    "positions": (("fibre", "node", "xyz"), "f", {
        "units": _LENGTH_UNITS,
        "long_name": "fibre centreline positions on the type-2 Chebyshev nodes",
        "comment": "lab frame at the strain given by the global attribute strain; "
                   "unwrapped (each fibre continuous, may extend outside the box); "
                   + _LENGTH_COMMENT,
    }),
    "groups": (("fibre",), "i", {
        "units": "1",
        "long_name": "subnetwork label of each fibre (0, 1, ...)",
    }),
    "link_fibres": (("link", "end"), "i", {
        "units": "1",
        "long_name": "fibre index (0-based) of each link end",
    }),
    "link_sites": (("link", "end"), "i", {
        "units": "1",
        "long_name": "uniform binding-site index (0-based) of each link end",
    }),
    "link_shifts": (("link", "xyz"), "i", {
        "units": "1",
        "long_name": "periodic image (n_x, n_y, n_z) of the second link end",
        "comment": "deforming coordinates: lab translation L*(n_x + g*n_y, n_y, n_z) "
                   "at strain g; link vector r = X_site(end 0) - X_site(end 1) - "
                   "translation",
    }),
    "rest_lengths": (("link",), "f", {
        "units": _LENGTH_UNITS,
        "long_name": "rest length of each link",
        "comment": _LENGTH_COMMENT,
    }),
}


def _check_attr_value(key, value):
    """Provenance attributes must be storable as netCDF attributes."""
    if not isinstance(key, str) or not key:
        raise ValueError(f"attrs key {key!r} must be a non-empty string")
    if key in _RESERVED_ATTRS:
        raise ValueError(f"attrs key {key!r} is reserved by the file format")
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"attrs[{key!r}] is a bool, which netCDF cannot store; use 0/1")
    if isinstance(value, (str, numbers.Integral, numbers.Real)):
        return
    arr = np.asarray(value)
    if arr.ndim == 1 and arr.size and arr.dtype.kind in "iuf":
        return
    raise ValueError(f"attrs[{key!r}] = {value!r}: provenance values must be str, "
                     "numbers or non-empty 1-D numeric sequences")


@dataclass(eq=False)
class Network:
    """A cross-linked fibre network.

    Attributes
    ----------
    positions : float64 (n_fibres, N+1, 3)
        Node positions on the type-2 Chebyshev grid, unwrapped, lab frame
        (at strain ``strain``).
    groups : int64 (n_fibres,)
        Subnetwork label per fibre (0 or 1 for a double network).
    link_fibres : int64 (n_links, 2)
        Fibres (i, j) joined by each link, ``i != j``.
    link_sites : int64 (n_links, 2)
        Uniform binding sites (p, q), ``0 <= p, q < n_uniform``.
    link_shifts : int64 (n_links, 3)
        Image n of the second end: ``r = R_u[p] X_i - R_u[q] X_j - L (n_x + g n_y, n_y, n_z)``.
    rest_lengths : float64 (n_links,)
        Rest length per link.
    box : float
        Periodic cube side L.
    length : float
        Fibre length l.
    radius : float
        Fibre radius a.
    n_tangent : int
        Number of tangent nodes N (positions have N+1 nodes).
    n_uniform : int
        Number of uniform binding sites per fibre N_u.
    attrs : dict
        Provenance (str / numbers / 1-D numeric sequences), written as global
        file attributes.
    strain : float
        Lees-Edwards strain g at which ``positions`` are given (0 for a
        freshly built network).  Needed to turn ``link_shifts`` into lab
        vectors; a network saved in the middle of a shear run stays
        self-contained.

    Construction validates everything; errors are ``ValueError`` naming the
    offending field.
    """

    positions: np.ndarray
    groups: np.ndarray
    link_fibres: np.ndarray
    link_sites: np.ndarray
    link_shifts: np.ndarray
    rest_lengths: np.ndarray
    box: float
    length: float
    radius: float
    n_tangent: int
    n_uniform: int
    attrs: dict = field(default_factory=dict)
    strain: float = 0.0

    def __post_init__(self):
        if not isinstance(self.strain, numbers.Real) or not math.isfinite(self.strain):
            raise ValueError(f"strain must be finite, got {self.strain!r}")
        self.strain = float(self.strain)
        for name in ("box", "length"):
            v = getattr(self, name)
            if not isinstance(v, numbers.Real) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"{name} must be positive and finite, got {v!r}")
            setattr(self, name, float(v))
        if (not isinstance(self.radius, numbers.Real) or not math.isfinite(self.radius)
                or self.radius < 0):
            raise ValueError(f"radius must be finite and >= 0, got {self.radius!r}")
        self.radius = float(self.radius)
        for name, low in (("n_tangent", 4), ("n_uniform", 2)):
            v = getattr(self, name)
            if not isinstance(v, numbers.Integral) or isinstance(v, bool) or v < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {v!r}")
            setattr(self, name, int(v))

        X = np.asarray(self.positions)
        if X.ndim != 3 or X.shape[1:] != (self.n_tangent + 1, 3):
            raise ValueError(f"positions must have shape (n_fibres, {self.n_tangent + 1}, 3) "
                             f"(n_tangent = {self.n_tangent}), got {X.shape}")
        if X.dtype.kind not in "iuf":
            raise ValueError(f"positions must be real numbers, got dtype {X.dtype}")
        X = np.ascontiguousarray(X, dtype=np.float64)
        if not np.all(np.isfinite(X)):
            k = int(np.flatnonzero(~np.all(np.isfinite(X), axis=(1, 2)))[0])
            raise ValueError(f"positions of fibre {k} are not finite")
        self.positions = X
        nf = X.shape[0]

        g = np.asarray(self.groups)
        if g.shape != (nf,):
            raise ValueError(f"groups must have shape ({nf},), got {g.shape}")
        if g.dtype.kind not in "iu" and not (g.size == 0 and g.dtype.kind == "f"):
            raise ValueError(f"groups must hold integers, got dtype {g.dtype}")
        g = np.ascontiguousarray(g, dtype=np.int64)
        if nf and g.min() < 0:
            k = int(np.argmax(g < 0))
            raise ValueError(f"groups[{k}] = {g[k]} must be >= 0")
        self.groups = g

        L = validate_link_arrays(self.link_fibres, self.link_sites, self.link_shifts,
                                 self.rest_lengths, nf, self.n_uniform,
                                 names=("link_fibres", "link_sites", "link_shifts",
                                        "rest_lengths"))
        self.link_fibres, self.link_sites = L.fibres, L.sites
        self.link_shifts, self.rest_lengths = L.shifts, L.rest_lengths

        if not isinstance(self.attrs, dict):
            raise ValueError(f"attrs must be a dict, got {type(self.attrs).__name__}")
        for k, v in self.attrs.items():
            _check_attr_value(k, v)
        self.attrs = dict(self.attrs)

    # -- convenience -------------------------------------------------------

    @property
    def n_fibres(self) -> int:
        """Number of fibres."""
        return int(self.positions.shape[0])

    @property
    def n_links(self) -> int:
        """Number of links."""
        return int(self.link_fibres.shape[0])

    @property
    def links(self) -> Links:
        """The link table as a :class:`fibrenet.core.links.Links`."""
        return Links(self.link_fibres, self.link_sites, self.link_shifts, self.rest_lengths)

    @property
    def discretisation(self):
        """The :class:`~fibrenet.core.chebyshev.Discretisation` of the fibres."""
        return discretisation(self.n_tangent, self.n_uniform, self.length)

    # -- physical checks ---------------------------------------------------

    def check_physical(self) -> None:
        """Refuse a network no shear run should start from (ValueError naming why).

        Beyond the shapes and index ranges checked on construction, a network
        read from a file must be physically consistent:

        * the box is not smaller than the fibre length (a fibre would
          overlap its own periodic images, which neither links nor sterics
          see);
        * every fibre is inextensible (unit tangents to 1e-6);
        * every link, with its image shift at the network's strain, is
          shorter than half the box: the link vector is then the unique
          minimum image (the shift cannot be checked by its size alone,
          since positions are unwrapped and fibres may have diffused many
          boxes away);
        * no link is listed twice (same two sites and image), unless the
          global attribute ``repeated_links = 1`` declares parallel linkers
          between two sites on purpose.
        """
        if self.box < self.length:
            raise ValueError(f"box: {self.box:g} is smaller than the fibre length "
                             f"{self.length:g}; a fibre would overlap its own periodic images")
        if self.n_fibres:
            from ..dynamics.simulation import tangents_from_positions
            tangents_from_positions(self.positions, self.discretisation)
        if not self.n_links:
            return
        from ..core.links import link_vectors

        r = link_vectors(self.positions, self.links, self.discretisation, self.box,
                         self.strain)
        length = np.linalg.norm(r, axis=1)
        if not np.all(length < 0.5 * self.box):
            k = int(np.argmax(np.where(np.isfinite(length), length, np.inf)))
            raise ValueError(f"link_shifts[{k}] = {self.link_shifts[k].tolist()}: link {k} "
                             f"(fibres {self.link_fibres[k].tolist()}) is {length[k]:.4g} long "
                             f"with this image shift, not shorter than box/2 = "
                             f"{0.5 * self.box:g}")
        if int(self.attrs.get("repeated_links", 0)) != 1:
            ends = self.link_fibres * self.n_uniform + self.link_sites
            flip = ends[:, 0] > ends[:, 1]
            key = np.concatenate([np.where(flip[:, None], ends[:, ::-1], ends),
                                  np.where(flip[:, None], -self.link_shifts,
                                           self.link_shifts)], axis=1)
            _, first, counts = np.unique(key, axis=0, return_index=True, return_counts=True)
            if np.any(counts > 1):
                dup = np.flatnonzero(np.all(key == key[first[np.argmax(counts > 1)]], axis=1))
                raise ValueError(f"link_fibres: links {dup.tolist()} join the same two sites "
                                 f"(fibres {self.link_fibres[dup[0]].tolist()}, sites "
                                 f"{self.link_sites[dup[0]].tolist()}) with the same image; "
                                 f"set the attribute repeated_links = 1 if parallel linkers "
                                 f"are intended")

    # -- xarray / netCDF ---------------------------------------------------

    def to_dataset(self):
        """The network as an :class:`xarray.Dataset` in the fibrenet-network format.

        Returns
        -------
        xarray.Dataset
            Dims ``fibre``, ``node`` (N+1), ``xyz`` (3), ``link``, ``end`` (2);
            variables as in ``docs/formats.md``; global attributes ``format``,
            ``format_version``, ``box``, ``length``, ``radius``, ``n_tangent``,
            ``n_uniform``, ``strain`` and the provenance ``attrs``.
        """
        import xarray as xr

        # attrs is a plain dict that callers update after construction (e.g.
        # with provenance): check it again here, before anything is written,
        # so a bad value fails with its key rather than deep inside netCDF
        for k, v in self.attrs.items():
            _check_attr_value(k, v)
        data = {name: getattr(self, name) for name in _VARIABLES}
        data_vars = {name: (dims, data[name], dict(attrs))
                     for name, (dims, _, attrs) in _VARIABLES.items()}
        gattrs = dict(self.attrs)
        gattrs.update(format=FORMAT_NAME, format_version=FORMAT_VERSION, box=self.box,
                      length=self.length, radius=self.radius, n_tangent=self.n_tangent,
                      n_uniform=self.n_uniform, strain=self.strain)
        return xr.Dataset(data_vars=data_vars, attrs=gattrs)

    @classmethod
    def from_dataset(cls, ds, check_physical: bool = True) -> "Network":
        """Build (and validate) a Network from a fibrenet-network Dataset.

        Parameters
        ----------
        ds : xarray.Dataset

        Raises
        ------
        ValueError
            Wrong format name or unsupported version, a missing global
            attribute or variable, a variable with the wrong dimensions, or
            any check of :class:`Network` (named field).
        """
        fmt = ds.attrs.get("format")
        if fmt != FORMAT_NAME:
            raise ValueError(f"format: expected {FORMAT_NAME!r}, got {fmt!r}")
        version = ds.attrs.get("format_version")
        if version is None:
            raise ValueError("format_version: missing global attribute")
        if int(version) != FORMAT_VERSION:
            raise ValueError(f"format_version: this fibrenet reads version "
                             f"{FORMAT_VERSION}, file has {version!r}")
        scalars = {}
        # every format attribute after format / format_version is a scalar field
        for name in _RESERVED_ATTRS[2:]:
            if name not in ds.attrs:
                raise ValueError(f"{name}: missing global attribute")
            v = np.asarray(ds.attrs[name])
            if v.ndim != 0:
                raise ValueError(f"{name}: global attribute must be a scalar, got {v!r}")
            scalars[name] = v.item()
        arrays = {}
        for name, (dims, _, _) in _VARIABLES.items():
            if name not in ds.variables:
                raise ValueError(f"{name}: missing variable")
            var = ds[name]
            if tuple(var.dims) != dims:
                raise ValueError(f"{name}: dimensions must be {dims}, got {tuple(var.dims)}")
            arrays[name] = np.asarray(var.values)
        provenance = {}
        for k, v in ds.attrs.items():
            if k in _RESERVED_ATTRS:
                continue
            # netCDF hands back numpy scalars: give back plain Python values,
            # as they were when saved (1-D sequences come back as arrays)
            if isinstance(v, np.generic):
                v = v.item()
            provenance[k] = v
        net = cls(**arrays, **scalars, attrs=provenance)
        if check_physical:
            net.check_physical()
        return net

    def save(self, path, groups: dict | None = None) -> None:
        """Write the network to a netCDF-4 file, atomically.

        The data go to a temporary file in the target folder, are flushed to
        disk, and the temporary file is then renamed over ``path``
        (``os.replace``): a reader sees either the old file or the complete
        new one, and an interrupted save leaves no file (and no temporary
        file) behind.

        Parameters
        ----------
        path : str or os.PathLike
            Target file.
        groups : dict of str to xarray.Dataset, optional
            Further datasets written as netCDF groups of the same file (e.g.
            the construction history), in the same atomic write.

        Raises
        ------
        FileNotFoundError
            If the folder of ``path`` does not exist (nothing is created).
        ValueError
            If ``attrs`` holds a value netCDF cannot store (nothing is created).
        """
        from ..io import atomic_write_dataset

        path = os.fspath(path)
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise FileNotFoundError(f"cannot save network to {path!r}: folder "
                                    f"{folder!r} does not exist")
        ds = self.to_dataset()
        atomic_write_dataset(ds, path, encoding={name: {"_FillValue": None}
                                                 for name in _VARIABLES}, groups=groups)

    @classmethod
    def load(cls, path, check_physical: bool = True) -> "Network":
        """Read and validate a network written by :meth:`save`.

        Parameters
        ----------
        path : str or os.PathLike
        check_physical : bool
            Also apply `check_physical` (default; off only to inspect a
            broken file).

        Raises
        ------
        FileNotFoundError
            If ``path`` does not exist.
        ValueError
            If the content is invalid (the message names the field).
        """
        import xarray as xr

        path = os.fspath(path)
        if not os.path.isfile(path):
            raise FileNotFoundError(f"no network file at {path!r}")
        try:
            ds = xr.open_dataset(path, engine="netcdf4", decode_times=False)
        except Exception as exc:                   # not netCDF, truncated, HDF errors
            raise ValueError(f"network: {path!r} is not a readable netCDF file "
                             f"({type(exc).__name__}: {exc})") from None
        with ds:
            try:
                ds.load()
            except Exception as exc:
                raise ValueError(f"network: {path!r} could not be read "
                                 f"({type(exc).__name__}: {exc})") from None
            try:
                return cls.from_dataset(ds, check_physical=check_physical)
            except ValueError as exc:
                raise ValueError(f"network {path!r}: {exc}") from None
