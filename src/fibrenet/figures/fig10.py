"""Fig. 10: Fourier coefficients a_n, b_n and magnitude vs n of both double
networks (one row each), all seeds, flow x, 5% strain."""

from . import _style as st

DIRECTION = "x"


def plot(runs, analysis, out: str) -> None:
    seeds = st.present(analysis, "seed")
    amplitude = st.small_amplitude(analysis)
    rows = [(st.variant_label(double),
             [(f"seed {seed}", st.seed_colour(k),
               dict(variant=double, amplitude=amplitude, direction=DIRECTION, seed=seed))
              for k, seed in enumerate(seeds)])
            for double in st.doubles(analysis)]
    st.mode_figure(analysis, rows, out,
                   f"double networks, {st.direction_label(DIRECTION)}, "
                   f"{st.amplitude_label(amplitude)}")
