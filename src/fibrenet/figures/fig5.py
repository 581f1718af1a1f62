"""Fig. 5: double networks 10/2 and 10/5 against their hypothesised
superpositions (sigma_single_a + sigma_single_b)/2, seed 1, flow x, at 5% and
100% strain (rows: double network, columns: amplitude)."""

from . import _style as st

DIRECTION = "x"


def plot(runs, analysis, out: str) -> None:
    seed = st.main_seed(runs)
    amplitudes = st.paper_amplitudes(runs)
    doubles = st.doubles(runs) or ["double"]   # no double network: empty panels
    fig, axes = st.subplots(max(len(doubles), 1), len(amplitudes))
    for row, double in zip(axes, doubles):
        colour = st.VARIANT_COLOURS.get(double)
        hyp = st.hypothesised_name(double)
        for ax, amp in zip(row, amplitudes):
            real = st.shear_stress(runs, double, amp, DIRECTION, seed)
            st.plot_loop(ax, runs, real, amp, color=colour, label=st.variant_label(double))
            superposed = st.hypothesised_stress(runs, double, amp, DIRECTION, seed)
            st.plot_loop(ax, runs, superposed, amp, color=colour, ls="--",
                         label=st.variant_label(hyp))
            st.lissajous_axes(ax, f"{st.variant_label(double)}, {st.amplitude_label(amp)}")
            st.legend(ax)
    fig.suptitle(f"double vs hypothesised double, seed {seed}, {st.direction_label(DIRECTION)}")
    st.save(fig, out)
