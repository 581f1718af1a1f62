"""Fig. 9: Fourier coefficients a_n, b_n and magnitude vs n of the single
l_p = 10 network, seed 1, flow x, y and z, 100% strain."""

from . import _style as st

def plot(runs, analysis, out: str) -> None:
    seed = st.main_seed(analysis)
    variant, amplitude = st.stiffest_single(analysis), st.large_amplitude(analysis)
    curves = [(st.direction_label(d), st.DIRECTION_COLOURS[d],
               dict(variant=variant, amplitude=amplitude, direction=d, seed=seed))
              for d in st.present(analysis, "direction", ("x", "y", "z"))]
    st.mode_figure(analysis, [("", curves)], out,
                   f"{st.variant_label(variant)}, seed {seed}, {st.amplitude_label(amplitude)}")
