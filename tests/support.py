"""What several test files share (the suite's ``pythonpath`` has this folder): the
closed-loop settings and running the command line in-process."""

#: The small exploration settings of the end-to-end tests (8 views at 480 x 360, a budget
#: of 3 probes): the closed loop in seconds per run.
LOOP_SETTINGS = {"touches": 3, "views": 8, "size": [480, 360], "report": True}
LOOP_OBJECTS = ("cube", "box:0.1,0.06,0.04")
#: the smallest exploration that runs end to end (a few seconds): for tests of what is
#: around a run (sweeps' bookkeeping, guards), not of the run's quality
FAST_SETTINGS = {"touches": 1, "views": 3, "size": [96, 72], "report": False}


def run(capsys, *argv):
    """``graspsense ARGV`` in-process: (exit code, stdout, stderr)."""
    from graspsense.planning.cli import main

    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def cylinder_envelope(r=0.03, centre=(0.01, 0.0), k=10, step_deg=20.0, height=0.05):
    """An extremal 3-D line fitted to a cylinder of radius ``r`` about a vertical axis
    through ``centre``: ``k`` contour generators ``step_deg`` apart, ``height`` tall."""
    import numpy as np

    from graspsense.perception.lines.lines3d import Line3D

    th = np.radians(step_deg) * np.arange(k)
    c = np.r_[centre, 0.0]
    feet = c + r * np.c_[np.cos(th), np.sin(th), np.zeros(k)]
    gens = np.stack([feet, feet + [0, 0, height]], axis=1)
    return Line3D(gens[k // 2].copy(), np.array([0.0, 0, 1]), radius=r, generators=gens,
                  centre=c, label="extremal")


def square_problem(harmonics="exact", kind="frictionless", constraints=None):
    """The planar square (side 2) with the hypercube task, 64 samples."""
    from graspsense.modeling.planar.contacts import ContactModel
    from graspsense.modeling.planar.contours import make_contour
    from graspsense.planning.planar.problem import PlanarProblem
    from graspsense.planning.tasks import hypercube

    return PlanarProblem(make_contour("square"), ContactModel(kind), hypercube(), 64,
                         harmonics, constraints)


# -- fuzzing a reader: valid files mutated ------------------------------------------------
RETYPES = (None, "x", "", -1, 0, 1e308, float("nan"), float("inf"), float("-inf"), True,
           False, [], {}, [[1, 2]], 10**30, "../../etc/passwd", "/etc/hostname")


def _json_paths(v, prefix=()):
    yield prefix
    if isinstance(v, dict):
        for k, x in v.items():
            yield from _json_paths(x, prefix + (k,))
    elif isinstance(v, list):
        for i, x in enumerate(v[:2]):
            yield from _json_paths(x, prefix + (i,))


def _with(v, path, new):
    import copy

    if not path:
        return new
    v = copy.deepcopy(v)
    cur = v
    for p in path[:-1]:
        cur = cur[p]
    cur[path[-1]] = new
    return v


def mutated_json(valid):
    """A hypothesis strategy of bytes: the JSON value ``valid`` truncated, a field retyped
    (null, strings, NaN, infinities, huge numbers, booleans, paths out), deepened, a list
    made huge, or random bytes."""
    import json

    from hypothesis import strategies as st

    text = json.dumps(valid)
    paths = list(_json_paths(valid))
    lists = [p for p in paths if isinstance(_get(valid, p), list) and _get(valid, p)]

    def huge(p):
        item = _get(valid, p)[0]
        return json.dumps(_with(valid, p, [item] * 20_000))

    parts = [
        st.integers(0, max(len(text) - 1, 0)).map(lambda k: text[:k]),
        st.tuples(st.sampled_from(paths), st.sampled_from(RETYPES)).map(
            lambda pv: json.dumps(_with(valid, pv[0], pv[1]))),
        st.integers(1, 3000).map(lambda d: "[" * d + text + "]" * d),
    ]
    if lists:
        parts.append(st.sampled_from(lists).map(huge))
    return st.one_of(*[p.map(lambda t: t.encode()) for p in parts],
                     st.binary(max_size=64))


def _get(v, path):
    for p in path:
        v = v[p]
    return v


def survives(read, path, raw: bytes, seconds: float = 5.0, megabytes: float = 500.0):
    """Write ``raw`` to ``path`` and call ``read(path)``: it must return, or raise
    ValueError, within ``seconds`` and ``megabytes`` of new Python and numpy memory
    (tracemalloc)."""
    import time
    import tracemalloc

    path.write_bytes(raw)
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        read(path)
    except ValueError:
        pass
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert time.perf_counter() - t0 < seconds
    assert peak < megabytes * 1e6, f"{peak / 1e6:.0f} MB"


#: the viewer's test model: two 10 mm right triangles, at z = 0 and z = 20 mm (m)
VIEW_TRIANGLES = [[[0.0, 0, 0], [0.01, 0, 0], [0, 0.01, 0]],
                  [[0.0, 0, 0.02], [0.01, 0, 0.02], [0, 0.01, 0.02]]]


def view_run(tmp_path, steps=4):
    """A run folder the viewer reads, made by hand: ``steps`` model steps (step 0 the
    first triangle, then both; prism heights 5 mm / (k + 1)), touches (a probe at
    (1, 2, 20) mm, a miss, a grasp contact at (3, 0, 0) mm) and the true mesh (the first
    triangle in the object frame, the object 1 m up in the world)."""
    import numpy as np

    from graspsense.modeling.base.files import write_json, write_obj
    from graspsense.perception.dataset.touches import Touch, write_touches

    tri = np.asarray(VIEW_TRIANGLES)

    def touch(p, reason, hit=True):
        p = np.asarray(p, dtype=float)
        return Touch(0.0, p + [0, 0, 0.05], np.array([0, 0, -1.0]), hit,
                     p if hit else None, np.array([0, 0, 1.0]) if hit else None, 1.0,
                     reason, None if hit else 0.05)

    run = tmp_path / "run"
    (run / "model").mkdir(parents=True)
    for k in range(steps):
        n = 1 + (k > 0)
        np.savez(run / "model" / f"step_{k:03d}.npz", triangles=tri[:n],
                 uncertainty=np.full(n, 5e-3 / (k + 1)))
    write_touches(run / "touches.jsonl", [touch([0.001, 0.002, 0.02], "task: contact 0"),
                                          touch([0.05, 0.0, 0.0], "random", hit=False),
                                          touch([0.003, 0.0, 0.0], "grasp: finger 1")])
    write_obj(run / "ground_truth" / "object.obj", tri[:1])
    X_WO = np.eye(4)
    X_WO[2, 3] = 1.0
    write_json(run / "ground_truth" / "pose.json", {"X_WO": X_WO.tolist()})
    return run


#: The camera of the synthetic silhouette tests: 640 x 480 pixels, focal length 600 px.
SILHOUETTE_K = ((600.0, 0.0, 319.5), (0.0, 600.0, 239.5), (0.0, 0.0, 1.0))


def orbit_poses(views=24, radius=0.3, elevation_deg=25.0):
    """``X_WC`` (views, 4, 4) of cameras on a circle about the world z axis, ``elevation_deg``
    up, each aimed at the origin (``sim.camera.orbit``, OpenCV axes)."""
    from graspsense.sim.camera import orbit

    return orbit((0.0, 0.0, 0.0), radius, views, (elevation_deg,))


def ellipsoid_mask(X_WC, axes, K=SILHOUETTE_K, size=(640, 480)):
    """The silhouette (H, W) bool of the ellipsoid ``sum (x_i / a_i)^2 = 1`` at the origin:
    a pixel is in it when its ray meets the ellipsoid (the ray's quadratic has a root)."""
    import numpy as np

    W, H = size
    S = 1 / np.asarray(axes, dtype=float)
    v, u = np.mgrid[0:H, 0:W]
    d = np.c_[u.ravel(), v.ravel(), np.ones(u.size)] @ np.linalg.inv(np.asarray(K)).T \
        @ X_WC[:3, :3].T
    c = X_WC[:3, 3]
    A = ((d * S) ** 2).sum(1)
    B = 2 * ((d * S) * (c * S)).sum(1)
    C = ((c * S) ** 2).sum() - 1
    return (B * B - 4 * A * C >= 0).reshape(H, W)
