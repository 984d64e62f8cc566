"""Look at a run's model in 3-D: the patch model after any step, the touches and grasp
contacts that led to it, and the true mesh.

:func:`load_scene` reads it from a run directory (world frame, metres).
:func:`write_view_html` writes it as one self-contained HTML page: a small canvas
renderer written here, no scripts or data fetched from anywhere, so it opens offline and
from a report beside it. Drag to turn, wheel to zoom, the boxes to show or hide a layer.
:func:`show_window` opens the same scene in Open3D's viewer where there is a display.
"""

from __future__ import annotations

import html
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["ViewScene", "load_scene", "write_view_html", "show_window", "model_steps"]


@dataclass(frozen=True, repr=False)
class ViewScene:
    """What the viewer shows, world frame.

    Attributes
    ----------
    name : str
        The run's object and seed, for the title.
    step, steps : int
        The model step shown (0: vision, ``k``: after ``k`` touches and grasp contacts)
        and how many the run has.
    triangles_W : ndarray, shape (n, 3, 3), float64
        The patch model's triangles (m).
    uncertainty_m : ndarray, shape (n,), float64
        Each patch's prism height (m).
    probes_W, probe_normals_W : ndarray, shape (k, 3), float64
        The probe touches that hit, up to this step: points (m) and outward unit normals.
    contacts_W : ndarray, shape (c, 3), float64
        The grasp contacts integrated up to this step (m).
    truth_W : ndarray, shape (m, 3, 3), float64, or None
        The true mesh (m), when the run has its ground truth.
    """

    name: str
    step: int
    steps: int
    triangles_W: np.ndarray
    uncertainty_m: np.ndarray
    probes_W: np.ndarray
    probe_normals_W: np.ndarray
    contacts_W: np.ndarray
    truth_W: np.ndarray | None

    def __repr__(self) -> str:
        truth = "no truth" if self.truth_W is None else f"truth {len(self.truth_W)} triangles"
        return (f"ViewScene({self.name}, step {self.step} of {self.steps - 1}: "
                f"{len(self.triangles_W)} patches, {len(self.probes_W)} probes, "
                f"{len(self.contacts_W)} contacts, {truth})")


def model_steps(run_dir) -> list[Path]:
    """The run's ``model/step_NNN.npz`` files in step order; raises ``ValueError`` when
    it has none (not an ``explore`` run, or not a run)."""
    run = Path(run_dir)
    if not run.is_dir():
        raise ValueError(f"no run directory {run}")
    steps = sorted((run / "model").glob("step_[0-9][0-9][0-9].npz"))
    if not steps:
        raise ValueError(f"{run} has no model steps (model/step_NNN.npz): view takes the "
                         "folder of a 'graspsense explore' run")
    return steps


def load_scene(run_dir, step: int | None = None) -> ViewScene:
    """The scene of ``run_dir`` after model step ``step`` (default: the last).

    Raises
    ------
    ValueError
        Not a run with model steps, a step out of range, or a malformed file (named).
    """
    from graspsense.modeling.base.checks import load_npz
    from graspsense.perception.dataset.runs import read_manifest
    from graspsense.perception.dataset.touches import read_touches

    run = Path(run_dir)
    steps = model_steps(run)
    if step is None:
        step = len(steps) - 1
    if not 0 <= step < len(steps):
        raise ValueError(f"--step must be 0 to {len(steps) - 1} for {run} (it has "
                         f"{len(steps)} model steps), got {step}")
    arrays = load_npz(steps[step], "model step")
    tris = np.asarray(arrays["triangles"], dtype=np.float64).reshape(-1, 3, 3)
    unc = np.asarray(arrays["uncertainty"], dtype=np.float64).reshape(-1)
    if len(unc) != len(tris):
        raise ValueError(f"{steps[step]}: {len(tris)} triangles but {len(unc)} uncertainties")
    touches = read_touches(run / "touches.jsonl")[:step] if (run / "touches.jsonl").exists() \
        else []
    hits = [t for t in touches if t.hit]
    probes = [t for t in hits if not t.reason.startswith("grasp")]
    grasp = [t for t in hits if t.reason.startswith("grasp")]
    try:
        m = read_manifest(run)
        name = f"{m.object} seed {m.seed}"
    except ValueError:
        name = run.name
    return ViewScene(name, step, len(steps), tris, unc, _rows([t.point for t in probes]),
                     _rows([t.normal for t in probes]), _rows([t.point for t in grasp]),
                     _truth(run))


def _rows(vectors) -> np.ndarray:
    return np.asarray(vectors, dtype=np.float64).reshape(-1, 3)


def _truth(run: Path) -> np.ndarray | None:
    if not (run / "ground_truth" / "object.obj").is_file():
        return None
    from graspsense.perception.dataset.runs import read_ground_truth

    gt = read_ground_truth(run)
    X_WO = np.asarray(gt["X_WO"], dtype=np.float64)
    tris_O = np.asarray(gt["triangles"], dtype=np.float64)
    return tris_O @ X_WO[:3, :3].T + X_WO[:3, 3]


def _scene_json(scene: ViewScene) -> str:
    """The scene in millimetres, 0.01 mm resolution, centred on the model."""
    centre = scene.triangles_W.reshape(-1, 3).mean(0) if len(scene.triangles_W) else \
        np.zeros(3)

    def mm(a):
        return np.round((np.asarray(a).reshape(-1, 3) - centre) * 1e3, 2).reshape(-1).tolist()

    data = {
        "name": scene.name, "step": scene.step, "steps": scene.steps,
        "model": mm(scene.triangles_W),
        "uncertainty": np.round(scene.uncertainty_m * 1e3, 3).tolist(),
        "truth": None if scene.truth_W is None else mm(scene.truth_W),
        "probes": mm(scene.probes_W),
        "normals": np.round(scene.probe_normals_W, 4).reshape(-1).tolist(),
        "contacts": mm(scene.contacts_W),
    }
    return json.dumps(data, separators=(",", ":"), allow_nan=False)


def write_view_html(scene: ViewScene, path) -> Path:
    """Write ``scene`` as one interactive, offline HTML page at ``path`` (atomically);
    returns the path."""
    from graspsense.modeling.base.files import write_text

    page = Path(__file__).with_name("viewer.html").read_text()
    page = page.replace("__TITLE__", html.escape(f"graspsense: {scene.name}, model step "
                                                 f"{scene.step} of {scene.steps - 1}"))
    page = page.replace("__SCENE__", _scene_json(scene).replace("</", "<\\/"))
    return write_text(path, page)


def show_window(scene: ViewScene) -> None:  # pragma: no cover - needs a display
    """Open ``scene`` in Open3D's viewer (blocks until the window closes): the model
    coloured by prism height, the truth as a grey wireframe, probes as red spheres and
    grasp contacts as blue ones."""
    import open3d as o3d

    def mesh(tris, colours):
        m = o3d.geometry.TriangleMesh()
        m.vertices = o3d.utility.Vector3dVector(tris.reshape(-1, 3))
        m.triangles = o3d.utility.Vector3iVector(np.arange(3 * len(tris)).reshape(-1, 3))
        m.vertex_colors = o3d.utility.Vector3dVector(np.repeat(colours, 3, axis=0))
        m.compute_triangle_normals()
        return m

    top = max(float(scene.uncertainty_m.max(initial=0.0)), 1e-6)
    c = np.clip(scene.uncertainty_m / top, 0, 1)[:, None]
    geoms = [mesh(scene.triangles_W, (1 - c) * [0.2, 0.6, 0.9] + c * [0.95, 0.6, 0.1])]
    if scene.truth_W is not None:
        geoms.append(o3d.geometry.LineSet.create_from_triangle_mesh(
            mesh(scene.truth_W, np.full((len(scene.truth_W), 3), 0.5))))
    for pts, colour in ((scene.probes_W, [0.85, 0.1, 0.1]), (scene.contacts_W, [0.1, 0.2, 0.9])):
        for p in pts:
            s = o3d.geometry.TriangleMesh.create_sphere(radius=0.002)
            s.translate(p)
            s.paint_uniform_color(colour)
            geoms.append(s)
    o3d.visualization.draw_geometries(geoms, window_name=f"graspsense: {scene.name}")
