"""Fig. 2: the constructed networks, one 3D panel per seed: fibre
centrelines of the single network (top row, one colour) and of the double
network (bottom row, coloured by subnetwork label).  Both variants share the
same network; only the labels' bending stiffnesses differ."""

import itertools

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from . import _style as st

SINGLE_COLOUR = "0.35"


def _box_edges(ax, box: float) -> None:
    """Dashed edges of the periodic cell [0, box)^3."""
    corners = np.array(list(itertools.product((0.0, box), repeat=3)))
    for a, b in itertools.combinations(corners, 2):
        if np.count_nonzero(a != b) == 1:
            ax.plot(*zip(a, b), color="0.7", lw=0.6, ls="--")


def _network(ax, positions, colours, box) -> None:
    ok = np.all(np.isfinite(positions), axis=(1, 2))
    positions = positions[ok]
    colours = [c for c, keep in zip(colours, ok) if keep]
    if box:
        _box_edges(ax, box)
    if len(positions):
        ax.add_collection3d(Line3DCollection(list(positions), colors=colours, lw=0.8))
        pts = positions.reshape(-1, 3)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        if box:
            lo, hi = np.minimum(lo, 0.0), np.maximum(hi, box)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
    else:
        st.no_data(ax)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.tick_params(labelsize="x-small", pad=0)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(3))  # few ticks: no overlap in 3D


def plot(runs, analysis, out: str) -> None:
    box = float(runs.attrs.get("box", 0.0)) or None
    seeds = st.present(runs, "seed") or [1]
    fig, axes = st.subplots(2, len(seeds), panel=(3.6, 3.6),
                            subplot_kw={"projection": "3d"})
    for c, seed in enumerate(seeds):
        pos = st.select(runs.get("network_positions"), seed=seed)
        groups = st.select(runs.get("network_groups"), seed=seed)
        if pos is None:
            positions = np.empty((0, 1, 3))
        else:
            positions = pos.transpose("fibre", "node", "xyz").values.astype(float)
        labels = (np.zeros(len(positions), int) if groups is None
                  else np.nan_to_num(groups.values).astype(int))
        _network(axes[0, c], positions, [SINGLE_COLOUR] * len(positions), box)
        axes[0, c].set_title(f"single, seed {seed}")
        _network(axes[1, c], positions,
                 [st.GROUP_COLOURS[g % 2] for g in labels], box)
        axes[1, c].set_title(f"double, seed {seed}")
    handles = [Line2D([], [], color=SINGLE_COLOUR, label="single network")] + [
        Line2D([], [], color=st.GROUP_COLOURS[g], label=f"subnetwork {g}") for g in (0, 1)]
    # one legend column per panel column, at most 3 (one seed: a narrow figure)
    ncol = min(3, len(seeds))
    fig.legend(handles=handles, loc="lower center", ncol=ncol, frameon=False,
               fontsize="small")
    fig.suptitle("constructed networks")
    st.save(fig, out, rect=(0, 0.06 * (3 // ncol + 1) / 2, 1, 1))
