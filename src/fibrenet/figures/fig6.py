"""Fig. 6: double networks at 100% strain, shear stress split by subnetwork
(each group summed over mechanisms) and the total, last cycle.  Columns:
flow direction; rows: seeds, first for double 10/2, then for double 10/5."""

from . import _style as st


def plot(runs, analysis, out: str) -> None:
    amp = st.large_amplitude(runs)
    doubles = st.doubles(runs) or ["double"]   # no double network: empty panels
    seeds = st.present(runs, "seed") or [1]
    directions = st.present(runs, "direction", ("x", "y", "z")) or ["x"]
    rows = [(d, s) for d in doubles for s in seeds]
    fig, axes = st.subplots(len(rows), len(directions), panel=(3.0, 2.5),
                            sharex=True, sharey="row")
    for r, (double, seed) in enumerate(rows):
        for c, direction in enumerate(directions):
            ax = axes[r, c]
            groups = st.stress_fg(runs, double, amp, direction, seed, keep="group")
            if groups is not None:
                for g in groups["group"].values:
                    st.plot_loop(ax, runs, st.select(groups, group=g), amp,
                                 color=st.GROUP_COLOURS[int(g) % 2],
                                 label=st.group_label(runs, double, g))
            total = st.shear_stress(runs, double, amp, direction, seed)
            st.plot_loop(ax, runs, total, amp, color=st.TOTAL_COLOUR, lw=1.2, label="total")
            st.lissajous_axes(ax, f"{st.variant_label(double)}, seed {seed}, "
                              f"{st.direction_label(direction)}",
                              xlabel=r == len(rows) - 1, ylabel=c == 0)
            ax.title.set_fontsize("small")
            if not st.has_data(ax):
                st.no_data(ax)
    # one legend per double network (labels name its subnetworks)
    for r, (double, seed) in enumerate(rows):
        if seed == seeds[0] and st.has_data(axes[r, -1]):
            # beside the last panel, off the curves
            st.legend(axes[r, -1], loc="upper left", bbox_to_anchor=(1.02, 1.0),
                      borderaxespad=0.0, fontsize="x-small")
    fig.suptitle(f"double networks, {st.amplitude_label(amp)}: stress by subnetwork")
    st.save(fig, out)
