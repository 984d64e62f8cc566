"""modeling.bench: bookkeeping of the model benchmark (no timing is asserted)."""

import numpy as np
import pytest

from graspsense.modeling.bench import (
    bench_estimators,
    bench_update,
    refinement_experiment,
    sphere_patches,
)


def test_sphere_patches_has_exactly_n_outward_triangles():
    for n in (100, 1000):
        t = sphere_patches(n)
        assert len(t) == n
        c = np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])
        assert np.all(np.einsum("ij,ij->i", c, t.mean(axis=1)) > 0)
    with pytest.raises(ValueError, match="even number"):
        sphere_patches(101)


def test_update_rows():
    rows = bench_update(sizes=(100, 1000), updates=3)
    assert [r["patches"] for r in rows] == [100, 1000]
    for r in rows:
        assert r["speedup_add"] == pytest.approx(
            r["batch_recompute_median_s"] / r["add_touch_triangle_median_s"])
        assert r["add_touch_triangle_cells_median"] >= 1
        # a touch through the local estimate subdivides its window and changes cells
        assert r["local_touch_pieces_median"] > 1 and r["local_touch_cells_median"] >= 1


@pytest.mark.slow
def test_estimators_and_refinement_report():
    e = bench_estimators(grid=(32, 16), harmonics=(4, 4))
    assert e["partial"]["wls_rms_at_observed"] < e["partial"]["dft_rms_at_observed"]
    r = refinement_experiment(counts=(0, 5), samples=4000)
    assert [x["touches"] for x in r["uniform"]] == [0, 5]
    assert r["uniform"][1]["chamfer_m"] < r["uniform"][0]["chamfer_m"]
    # the seed's rules beside, on the same touches: the same start, and touch helps too
    lit = r["literal"]["uniform"]
    assert lit[0]["chamfer_m"] == r["uniform"][0]["chamfer_m"]
    assert lit[1]["chamfer_m"] < lit[0]["chamfer_m"] and lit[1]["patches"] < r["uniform"][1][
        "patches"]
