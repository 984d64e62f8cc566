"""planning.loop.figures: each run of the loop draws its figures as real PNGs."""

import pytest

pytestmark = pytest.mark.slow


def test_the_loop_figures_of_a_run_are_pngs(loop_runs):
    root, _ = loop_runs
    for d in sorted((root / "runs").iterdir()):
        for name in ("patches_touch", "spectra", "trace", "contacts", "wrench"):
            assert (d / "figures" / f"{name}.png").read_bytes()[:4] == b"\x89PNG", (d, name)
