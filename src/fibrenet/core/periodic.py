"""Lees-Edwards periodic geometry of the sheared cube (docs/model.md section 7).

Convention (used by every module of fibrenet):

* simple shear with flow along x, gradient along y, vorticity along z;
* strain ``g`` (dimensionless); deforming coordinates ``x' = x - g y``,
  ``y' = y``, ``z' = z``;
* a periodic image is labelled by an integer triple ``n = (n_x, n_y, n_z)``
  that is fixed in *deforming* coordinates.  Its lab-frame translation at
  strain ``g`` is ``L (n_x + g n_y, n_y, n_z)``.

In deforming coordinates the lattice of images is the plain cubic lattice
``L Z^3`` at every strain, which is what makes the wrapping below a simple
floor; the Lees-Edwards offset only appears when a deforming-coordinate
separation is turned back into a lab-frame one (``dx = dx' + g dy``).

The strains ``g`` and ``g + 1`` give the same lattice of lab-frame translations
(only the labelling of the images changes), so code that needs a bounded
strain (cell lists) may reduce ``g`` to ``[-1/2, 1/2]`` with
:func:`reduce_strain`; the functions here work with the strain as given, so
the image labels they return refer to that strain.

The numba kernels (``_name``) take plain float64 / int64 arrays and write into
preallocated outputs; the public wrappers validate and allocate.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "reduce_strain",
    "image_shift_vectors",
    "to_deforming",
    "to_lab",
    "wrap_deforming",
    "minimum_image",
    "cell_list",
    "neighbour_cell",
]


# ---------------------------------------------------------------------------
# numba kernels
# ---------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def _image_shift_vectors(shifts, box, strain, out):
    """Lab-frame translation of each integer image ``shifts[k]`` into ``out[k]``."""
    for k in range(shifts.shape[0]):
        out[k, 0] = box * (shifts[k, 0] + strain * shifts[k, 1])
        out[k, 1] = box * shifts[k, 1]
        out[k, 2] = box * shifts[k, 2]


@njit(cache=True, error_model="numpy")
def _wrap_coordinate(v, box):
    """Return (w, n) with ``v = w + n box`` and ``0 <= w < box`` exactly.

    ``v - box floor(v / box)`` can land on ``box`` itself (tiny negative v) or
    just below zero (v a hair under a multiple of box, v/box rounding up);
    both are corrected so that callers can index cells with ``int(w / h)``
    without a bounds surprise.
    """
    n = math.floor(v / box)
    w = v - n * box
    if w < 0.0:
        w += box
        n -= 1.0
    if w >= box:
        w -= box
        n += 1.0
    if w < 0.0 or w >= box:
        # only reachable when |w| is below round-off of box: it is zero
        w = 0.0
    return w, np.int64(n)


@njit(cache=True, error_model="numpy")
def wrap_deforming_into(points, box, strain, out, images):
    """Deforming coordinates of ``points`` wrapped into [0, box)^3.

    ``points`` are lab-frame; ``out[k]`` gets the deforming coordinates
    ``(x - g y, y, z)`` reduced into the primary cell and ``images[k]`` the
    integer image n with ``points[k] = to_lab(out[k]) + L (n_x + g n_y, n_y, n_z)``.

    Unvalidated in-place kernel: the caller validates shapes, dtypes and values.
    """
    for k in range(points.shape[0]):
        u = points[k, 0] - strain * points[k, 1]
        w, n = _wrap_coordinate(u, box)
        out[k, 0] = w
        images[k, 0] = n
        w, n = _wrap_coordinate(points[k, 1], box)
        out[k, 1] = w
        images[k, 1] = n
        w, n = _wrap_coordinate(points[k, 2], box)
        out[k, 2] = w
        images[k, 2] = n


@njit(cache=True, error_model="numpy")
def _minimum_image_one(dx, dy, dz, box, strain):
    """Lees-Edwards reduction of one separation; returns (dx, dy, dz, nx, ny, nz).

    Order matters: the y image is removed first because removing it moves x
    by the strain offset ``g L n_y``; x is reduced afterwards, z is
    independent.  Rounding is ``floor(t + 1/2)`` so the result lies in
    [-L/2, L/2) in each lab component.
    """
    ny = math.floor(dy / box + 0.5)
    dy -= ny * box
    dx -= ny * strain * box
    nx = math.floor(dx / box + 0.5)
    dx -= nx * box
    nz = math.floor(dz / box + 0.5)
    dz -= nz * box
    return dx, dy, dz, np.int64(nx), np.int64(ny), np.int64(nz)


@njit(cache=True, error_model="numpy")
def _minimum_image(dr, box, strain, out, images):
    """Kernel of :func:`minimum_image`: one separation per row of ``dr``."""
    for k in range(dr.shape[0]):
        dx, dy, dz, nx, ny, nz = _minimum_image_one(dr[k, 0], dr[k, 1], dr[k, 2],
                                                    box, strain)
        out[k, 0] = dx
        out[k, 1] = dy
        out[k, 2] = dz
        images[k, 0] = nx
        images[k, 1] = ny
        images[k, 2] = nz


# ---------------------------------------------------------------------------
# validation helpers (shared with links / sterics / network)
# ---------------------------------------------------------------------------

def check_box(box) -> float:
    """``box`` as a float; ValueError unless positive and finite."""
    box = float(box)
    if not math.isfinite(box) or box <= 0.0:
        raise ValueError(f"box must be positive and finite, got {box!r}")
    return box


def check_strain(strain) -> float:
    """``strain`` as a float; ValueError unless finite."""
    strain = float(strain)
    if not math.isfinite(strain):
        raise ValueError(f"strain must be finite, got {strain!r}")
    return strain


def _as_vectors(a, name: str, dtype=np.float64):
    """(m, 3) contiguous array of ``dtype`` plus whether the input was 1-D (3,)."""
    arr = np.asarray(a)
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (m, 3) or (3,), got {np.shape(a)}")
    if dtype is np.int64:
        if arr.dtype.kind not in "iu":
            if arr.dtype.kind == "f" and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
                arr = arr.astype(np.int64)
            else:
                raise ValueError(f"{name} must hold integers, got dtype {arr.dtype}")
    elif not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return np.ascontiguousarray(arr, dtype=dtype), single


# ---------------------------------------------------------------------------
# public API
# ---------------------------------------------------------------------------

def reduce_strain(strain: float) -> float:
    """Strain reduced to [-1/2, 1/2] with the same lattice of image translations.

    Parameters
    ----------
    strain : float
        Lees-Edwards strain g.

    Returns
    -------
    float
        ``g - round(g)``.  ``g`` and the result generate the same set of
        lab-frame translations (an integer strain maps the lattice to itself),
        but the integer labels of individual images differ.
    """
    strain = check_strain(strain)
    return strain - math.floor(strain + 0.5)


def image_shift_vectors(shifts_int, box: float, strain: float) -> np.ndarray:
    """Lab-frame translation vectors of integer Lees-Edwards images.

    Parameters
    ----------
    shifts_int : array_like of int, shape (m, 3) or (3,)
        Image labels ``n = (n_x, n_y, n_z)`` in deforming coordinates.
    box : float
        Side L of the periodic cube.
    strain : float
        Strain g.

    Returns
    -------
    ndarray, float64, same leading shape as ``shifts_int``
        ``L (n_x + g n_y, n_y, n_z)`` per row.
    """
    shifts, single = _as_vectors(shifts_int, "shifts_int", np.int64)
    box = check_box(box)
    strain = check_strain(strain)
    out = np.empty(shifts.shape, dtype=np.float64)
    _image_shift_vectors(shifts, box, strain, out)
    return out[0] if single else out


def to_deforming(points, strain: float) -> np.ndarray:
    """Lab-frame points to deforming coordinates ``(x - g y, y, z)``.

    Parameters
    ----------
    points : array_like, shape (..., 3)
        Lab-frame coordinates.
    strain : float
        Strain g.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    strain = check_strain(strain)
    p = np.array(points, dtype=np.float64, copy=True)
    p[..., 0] -= strain * p[..., 1]
    return p


def to_lab(points_deforming, strain: float) -> np.ndarray:
    """Deforming coordinates ``(x', y, z)`` to lab-frame ``(x' + g y, y, z)``.

    Parameters
    ----------
    points_deforming : array_like, shape (..., 3)
        Deforming coordinates.
    strain : float
        Strain g.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    strain = check_strain(strain)
    p = np.array(points_deforming, dtype=np.float64, copy=True)
    p[..., 0] += strain * p[..., 1]
    return p


def wrap_deforming(points, box: float, strain: float):
    """Map lab-frame points into the primary cell of the deforming lattice.

    Parameters
    ----------
    points : array_like, shape (m, 3) or (3,)
        Lab-frame (possibly unwrapped) positions.
    box : float
        Side L of the periodic cube.
    strain : float
        Strain g.

    Returns
    -------
    wrapped : ndarray, float64, shape like ``points``
        *Deforming* coordinates ``(x - g y, y, z)`` of the wrapped point, each
        component in ``[0, L)``.  ``to_lab(wrapped, strain)`` gives the
        lab-frame position of the wrapped point (a sheared parallelepiped
        in the lab frame).
    images : ndarray, int64, shape like ``points``
        The integer image n removed:
        ``points == to_lab(wrapped, strain) + image_shift_vectors(images, box, strain)``
        up to round-off.
    """
    pts, single = _as_vectors(points, "points")
    box = check_box(box)
    strain = check_strain(strain)
    out = np.empty(pts.shape, dtype=np.float64)
    images = np.empty(pts.shape, dtype=np.int64)
    wrap_deforming_into(pts, box, strain, out, images)
    if single:
        return out[0], images[0]
    return out, images


def minimum_image(dr, box: float, strain: float):
    """Lees-Edwards minimum-image separation of lab-frame vectors.

    Parameters
    ----------
    dr : array_like, shape (m, 3) or (3,)
        Lab-frame separations ``x_a - x_b``.
    box : float
        Side L of the periodic cube.
    strain : float
        Strain g.

    Returns
    -------
    dr_min : ndarray, float64, shape like ``dr``
        ``dr - image_shift_vectors(n, box, strain)``, with every lab-frame
        component in ``[-L/2, L/2)``.
    n : ndarray, int64, shape like ``dr``
        The image removed.  For a link from point a to point b this is
        exactly the ``shift`` of the link convention
        ``r = x_a - x_b - shift_lab(n)``.

    Notes
    -----
    The y image is removed first (which moves x by ``g L n_y``), then x, then
    z.  The result is the unique lattice representative in the lab-frame
    cube ``[-L/2, L/2)^3``.  It is the shortest image whenever some image is
    shorter than ``L/2`` (such an image lies inside the cube); for longer
    separations a shorter image can lie outside the cube, which does not
    matter for links and steric cut-offs well below ``L/2``.
    """
    d, single = _as_vectors(dr, "dr")
    box = check_box(box)
    strain = check_strain(strain)
    out = np.empty(d.shape, dtype=np.float64)
    images = np.empty(d.shape, dtype=np.int64)
    _minimum_image(d, box, strain, out, images)
    if single:
        return out[0], images[0]
    return out, images


# ---------------------------------------------------------------------------
# cell list in deforming coordinates (steric pair search, Ewald near field)
# ---------------------------------------------------------------------------

@njit(cache=True, error_model="numpy")
def cell_list(Y, box, strain, r_cut, max_cells):
    """Cell list of points Y in wrapped deforming coordinates (see the
    `fibrenet.core.sterics` module docstring): returns (W, M, nc0, nc1, nc2, cell_of, start, order)."""
    n_pts = Y.shape[0]
    g = strain
    # wrapped deforming coordinates W and the image M removed by wrapping:
    # Y'_P = W_P + L M_P.  Points of one fibre can wrap differently (fibres
    # are unwrapped and stick out of the box), so "same fibre" only means
    # "self-interaction" when the *total* image between the unwrapped
    # points is zero, not the image between the wrapped cells.
    W = np.empty((n_pts, 3))
    M = np.empty((n_pts, 3), dtype=np.int64)
    wrap_deforming_into(Y, box, g, W, M)

    # cell counts: widest grid whose cells are still >= the required width
    nc0 = max(1, int(math.floor(box / (r_cut * math.sqrt(1.0 + g * g)))))
    nc1 = max(1, int(math.floor(box / r_cut)))
    nc2 = nc1
    # a sparse system (tiny cut-off, big box) could ask for far more cells
    # than memory allows; coarser cells stay correct (only wider than
    # needed), so the count is capped at max_cells
    limit = max(max_cells, 1)
    while nc0 * nc1 * nc2 > limit:
        f = (nc0 * nc1 * nc2 / limit) ** (1.0 / 3.0) * 1.01
        nc0 = max(1, int(nc0 / f))
        nc1 = max(1, int(nc1 / f))
        nc2 = max(1, int(nc2 / f))
    h0 = box / nc0
    h1 = box / nc1
    h2 = box / nc2
    n_cells = nc0 * nc1 * nc2
    cell_of = np.empty(n_pts, dtype=np.int64)
    counts = np.zeros(n_cells + 1, dtype=np.int64)
    for P in range(n_pts):
        c0 = min(int(W[P, 0] / h0), nc0 - 1)
        c1 = min(int(W[P, 1] / h1), nc1 - 1)
        c2 = min(int(W[P, 2] / h2), nc2 - 1)
        c = (c0 * nc1 + c1) * nc2 + c2
        cell_of[P] = c
        counts[c + 1] += 1
    start = np.cumsum(counts)
    # stable counting sort: points of a cell in increasing index order
    order = np.empty(n_pts, dtype=np.int64)
    fill = start[:-1].copy()
    for P in range(n_pts):
        c = cell_of[P]
        order[fill[c]] = P
        fill[c] += 1

    return W, M, nc0, nc1, nc2, cell_of, start, order


@njit(cache=True, error_model="numpy", inline="always")
def neighbour_cell(t, n):
    """Cell index t in [-1, n] wrapped into [0, n), and the image crossed."""
    if t < 0:
        return t + n, -1
    if t >= n:
        return t - n, 1
    return t, 0
