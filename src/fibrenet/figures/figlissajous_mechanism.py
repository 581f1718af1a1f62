"""Mechanism figure: Lissajous curve (last cycle) of the single l_p = 10
network, seed 1, flow x, 100% strain, with sigma_fg split into its
constraint, bending, cross-link and steric contributions (each summed over
subnetworks) and the total."""

from . import _style as st

DIRECTION = "x"


def plot(runs, analysis, out: str) -> None:
    seed, amp = st.main_seed(runs), st.large_amplitude(runs)
    variant = st.stiffest_single(runs)
    fig, axes = st.subplots(1, 1, panel=(5.6, 4.2))
    ax = axes[0, 0]
    parts = st.stress_fg(runs, variant, amp, DIRECTION, seed, keep="mechanism")
    if parts is not None:
        for mech in parts["mechanism"].values:
            st.plot_loop(ax, runs, st.select(parts, mechanism=mech), amp,
                         color=st.MECHANISM_COLOURS.get(str(mech)), label=str(mech))
    total = st.shear_stress(runs, variant, amp, DIRECTION, seed)
    st.plot_loop(ax, runs, total, amp, color=st.TOTAL_COLOUR, lw=1.5, label="total")
    st.lissajous_axes(ax, f"{st.variant_label(variant)}, seed {seed}, "
                      f"{st.direction_label(DIRECTION)}, {st.amplitude_label(amp)}")
    st.legend(ax)
    st.save(fig, out)
