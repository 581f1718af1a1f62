"""Fig. 7: Fourier coefficients a_n, b_n and magnitude vs n of the single
l_p = 10 network, all seeds, flow x, 5% strain."""

from . import _style as st

DIRECTION = "x"


def plot(runs, analysis, out: str) -> None:
    variant, amplitude = st.stiffest_single(analysis), st.small_amplitude(analysis)
    curves = [(f"seed {seed}", st.seed_colour(k),
               dict(variant=variant, amplitude=amplitude, direction=DIRECTION, seed=seed))
              for k, seed in enumerate(st.present(analysis, "seed"))]
    st.mode_figure(analysis, [("", curves)], out,
                   f"{st.variant_label(variant)}, {st.direction_label(DIRECTION)}, "
                   f"{st.amplitude_label(amplitude)}")
