"""planning.loop.bench: policies side by side (a tiny catalogue here; the full one in
`graspsense bench loop`)."""

import numpy as np
import pytest
from support import LOOP_SETTINGS

from graspsense.planning.loop.bench import bench_loop

pytestmark = pytest.mark.slow


def test_bench_loop_compares_the_policies_on_the_same_runs(tmp_path):
    r = bench_loop(seeds=1, workers=2, out=tmp_path, objects=("box:0.1,0.06,0.04",),
                   policies=("task", "random"), settings=LOOP_SETTINGS)
    assert {x["policy"] for x in r["rows"]} == {"task", "random"}
    for p in ("task", "random"):
        rows = [x for x in r["rows"] if x["policy"] == p]
        want = np.median([x["touches_to_hold"] if x["held"] else np.inf for x in rows])
        assert r["by_policy"][p]["median_touches_to_hold"] == want
    c = r["comparison"]["task_vs_random"]
    a, b = c["median_touches_to_hold"]
    assert c["fewer_touches"] == (a < b)
    assert r["median_wall_s"] > 0
