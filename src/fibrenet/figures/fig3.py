"""Fig. 3: Lissajous curves (last cycle) of the single l_p = 10 network,
all seeds, flow x, at 5% and 100% strain."""

from . import _style as st

DIRECTION = "x"


def plot(runs, analysis, out: str) -> None:
    variant, amplitudes = st.stiffest_single(runs), st.paper_amplitudes(runs)
    fig, axes = st.subplots(1, len(amplitudes))
    for ax, amp in zip(axes[0], amplitudes):
        for k, seed in enumerate(st.present(runs, "seed")):
            series = st.shear_stress(runs, variant, amp, DIRECTION, seed)
            st.plot_loop(ax, runs, series, amp, color=st.seed_colour(k), label=f"seed {seed}")
        st.lissajous_axes(ax, st.amplitude_label(amp))
        st.legend(ax)
    fig.suptitle(f"{st.variant_label(variant)}, {st.direction_label(DIRECTION)}")
    st.save(fig, out)
