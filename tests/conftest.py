"""Shared fixtures: seeded generators and small problems."""

import numpy as np
import pytest
from hypothesis import settings
from support import LOOP_OBJECTS, LOOP_SETTINGS

settings.register_profile("ci", max_examples=40, deadline=None, derandomize=True)
settings.register_profile("dev", max_examples=40, deadline=None)
settings.load_profile("ci")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture
def square():
    from graspsense.modeling.planar.contours import make_contour

    return make_contour("square")


@pytest.fixture(scope="module")
def side_cube():
    """A 6 cm cube as a spatial problem: friction 0.5, the hypercube task, contacts on the
    sides (between the caps)."""
    from graspsense.modeling.meshes import box_mesh
    from graspsense.modeling.spatial.contacts import ContactModel3D
    from graspsense.planning.spatial.problem import SpatialProblem
    from graspsense.planning.tasks import hypercube

    P = SpatialProblem(box_mesh((0.06, 0.06, 0.06)), ContactModel3D("friction", mu=0.5),
                       hypercube(6))
    P.v_range = P.side_band()
    return P


@pytest.fixture(scope="session")
def loop_runs(tmp_path_factory):
    """Explorations of LOOP_OBJECTS, one seed each (the cube's 1, the box's 0; the cube's
    run is the one the replay tests replay): ``(root, rows)``; the run directories are
    under root/runs.

    Made once per session: under pytest-xdist the first worker that asks runs them, in a
    folder all the workers share, while the others wait on a lock and then read its rows
    (every worker reads them from that file, so all see the same values)."""
    import fcntl
    import json
    import os

    from graspsense.planning.loop.sweep import run_one

    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent  # the session's folder, above each worker's own
    root, done = base / "one_by_one", base / "one_by_one" / "rows.json"
    with open(base / "one_by_one.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():
            root.mkdir(exist_ok=True)
            rows = [run_one(o, s, "task", str(root), LOOP_SETTINGS)
                    for o, s in zip(LOOP_OBJECTS, (1, 0), strict=True)]
            done.write_text(json.dumps(rows))
        rows = json.loads(done.read_text())
    return root, rows
