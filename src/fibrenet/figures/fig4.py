"""Fig. 4: Lissajous curves (last cycle) of the single l_p = 10 network,
seed 1, flow in x, y and z, at 5% and 100% strain."""

from . import _style as st

def plot(runs, analysis, out: str) -> None:
    seed = st.main_seed(runs)
    variant, amplitudes = st.stiffest_single(runs), st.paper_amplitudes(runs)
    fig, axes = st.subplots(1, len(amplitudes))
    for ax, amp in zip(axes[0], amplitudes):
        for direction in st.present(runs, "direction", ("x", "y", "z")):
            series = st.shear_stress(runs, variant, amp, direction, seed)
            st.plot_loop(ax, runs, series, amp, color=st.DIRECTION_COLOURS[direction],
                         label=st.direction_label(direction))
        st.lissajous_axes(ax, st.amplitude_label(amp))
        st.legend(ax)
    fig.suptitle(f"{st.variant_label(variant)}, seed {seed}")
    st.save(fig, out)
