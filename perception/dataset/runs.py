"""Camera models, frames and the run directory on disk (docs/design.md section 10): the
one module that owns the run directory's format, its file names, its versions, and the
readers and writers of its manifest, frames and ground truth.

A run directory holds::

    run.json              manifest: {"format": "graspsense.run/2", "kind", "object",
                          "seed", "config", "versions", "metrics"}; kind "render" (what
                          ``graspsense sim render`` wrote) or "explore" (a closed-loop
                          run, whose config holds the agent's)
    frames.json           {"format": "graspsense.frames/1", "width", "height", "K",
                          "frames": [{"index", "file", "X_WC", "t"}]}
    frames/NNNN.png       RGB images
    background/NNNN.png   the same views of the empty workcell (known background)
    transforms.json       the same cameras in the NeRF convention (OpenGL camera axes:
                          x right, y up, z backward; "camera_angle_x", "fl_x", "fl_y",
                          "cx", "cy", "w", "h", "frames": [{"file_path",
                          "transform_matrix"}])
    touches.jsonl         see perception.dataset.touches
    steps.jsonl, plan.jsonl, trial.json, model/, metrics.json, figures/, report.html
                          a closed-loop run's record (planning.loop)
    ground_truth/         object.obj (object frame), pose.json {"X_WO"},
                          depth/NNNN.npy (metric z-depth, m), masks/NNNN.png (object mask)

Versions read: ``graspsense.run/2``; ``graspsense-run-2`` (the same manifest, as closed-
loop runs spelt it before); ``graspsense.run/1`` (a render's manifest, before ``kind``:
read as kind "render"). Anything else is refused with a message naming the version found
and those read.

Poses are 4 x 4 ``X_WC`` (camera C in world W, OpenCV camera axes: x right, y down, z
forward). Writers are atomic: :class:`RunWriter` builds the directory under a temporary
name and renames it when complete, so an interrupted run leaves nothing half-written.
Readers validate and name the file and field that is wrong.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from graspsense.modeling.base.checks import check_array, check_int, check_number, inside

__all__ = [
    "CameraModel",
    "Frame",
    "RunManifest",
    "RunWriter",
    "check_pose",
    "read_frames",
    "read_transforms",
    "read_manifest",
    "read_ground_truth",
    "read_background",
    "read_png",
    "FRAMES_FORMAT",
    "RUN_FORMAT",
    "RUN_FILES",
    "OPENGL_FROM_OPENCV",
    "read_pose",
    "write_manifest",
    "manifest_version",
]

FRAMES_FORMAT = "graspsense.frames/1"
RUN_FORMAT = "graspsense.run/2"
#: Manifest versions a reader accepts, and the kind a manifest without one has.
_RUN_FORMATS_READ = {"graspsense.run/2": None, "graspsense-run-2": "explore",
                     "graspsense.run/1": "render"}
#: The names of a run directory's files and folders.
RUN_FILES = {
    "manifest": "run.json", "frames": "frames.json", "frames_dir": "frames",
    "transforms": "transforms.json", "background": "background",
    "touches": "touches.jsonl", "steps": "steps.jsonl", "plan": "plan.jsonl",
    "trial": "trial.json", "model": "model", "metrics": "metrics.json",
    "figures": "figures", "report": "report.html", "ground_truth": "ground_truth",
    "pose": "ground_truth/pose.json",
}
#: Right-multiplying X_WC by this turns OpenCV camera axes into OpenGL/NeRF ones.
OPENGL_FROM_OPENCV = np.diag([1.0, -1.0, -1.0, 1.0])


def check_pose(X, where: str = "pose") -> np.ndarray:
    """Validate a rigid 4 x 4 pose and return it as float64.

    Raises
    ------
    ValueError
        Wrong shape, non-finite entries, a last row other than (0, 0, 0, 1), or a rotation
        block that is not orthonormal with determinant +1 (to 1e-6).
    """
    X = check_array(X, where, (4, 4), finite=False)
    if not np.all(np.isfinite(X)):
        raise ValueError(f"{where}: non-finite entries")
    if np.abs(X).max() > 1e6:
        raise ValueError(f"{where}: entries up to {np.abs(X).max():.3g}; a pose's are at "
                         "most 1 (rotation) and 1e6 m (translation)")
    if not np.allclose(X[3], [0, 0, 0, 1], atol=1e-9):
        raise ValueError(f"{where}: last row must be (0, 0, 0, 1)")
    R = X[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ValueError(f"{where}: rotation is not rigid (orthonormal, det +1)")
    return X


@dataclass(frozen=True)
class CameraModel:
    """A pinhole camera.

    Attributes
    ----------
    K : ndarray, shape (3, 3)
        Intrinsics (pixels).
    width, height : int
        Image size (pixels).
    """

    K: np.ndarray
    width: int
    height: int

    def __post_init__(self):
        K = np.asarray(self.K, dtype=np.float64)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise ValueError(f"K must be a finite 3x3 with positive focal lengths, got {K}")
        if int(self.width) < 1 or int(self.height) < 1:
            raise ValueError(f"image size must be positive, got {self.width}x{self.height}")
        object.__setattr__(self, "K", K)

    @classmethod
    def from_fov(cls, fov_y_deg: float, width: int, height: int) -> CameraModel:
        """Square pixels, principal point at the image centre, vertical field of view."""
        if not 1.0 < fov_y_deg < 179.0:
            raise ValueError(f"field of view must be between 1 and 179 degrees, got {fov_y_deg}")
        f = 0.5 * height / np.tan(np.radians(fov_y_deg) / 2)
        return cls(np.array([[f, 0, width / 2], [0, f, height / 2], [0, 0, 1.0]]), width, height)

    def project(self, p_C: np.ndarray) -> np.ndarray:
        """Pixels (n, 2) of camera-frame points (n, 3) (OpenCV axes, z > 0)."""
        uvw = p_C @ self.K.T
        return uvw[:, :2] / uvw[:, 2:3]


@dataclass
class Frame:
    """One image with its pose.

    Attributes
    ----------
    index : int
    image : ndarray, shape (H, W, 3), uint8
    X_WC : ndarray, shape (4, 4)
    t : float
        Time (s).
    """

    index: int
    image: np.ndarray
    X_WC: np.ndarray
    t: float = 0.0


@dataclass
class RunManifest:
    """The manifest ``run.json``.

    Attributes
    ----------
    object, seed : str, int
        The object spec and the run's seed.
    config : dict
        Everything the run was made with (a closed-loop run's holds ``agent``).
    versions, metrics : dict
        Package versions; the summary metrics.
    format, kind : str
        The version read (written: always :data:`RUN_FORMAT`) and ``render`` or
        ``explore``.
    """

    object: str
    seed: int
    config: dict = field(default_factory=dict)
    versions: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)
    format: str = RUN_FORMAT
    kind: str = "render"


def _write_png(path: Path, img: np.ndarray) -> None:
    import cv2

    a = np.asarray(img)
    if a.dtype == bool:
        a = a.astype(np.uint8) * 255
    if a.ndim == 3:
        a = a[..., ::-1]  # RGB -> BGR for OpenCV
    if not cv2.imwrite(str(path), np.ascontiguousarray(a)):
        raise OSError(f"could not write image {path}")


def read_png(path, where: str | None = None) -> np.ndarray:
    """Read a PNG as RGB (H, W, 3) uint8, or (H, W) for single-channel files."""
    import cv2

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{where or path}: missing image file {path}")
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise ValueError(f"{where or path}: corrupt or unreadable image {path}")
    if img.ndim == 3:
        img = img[..., :3][..., ::-1]
    return np.ascontiguousarray(img)


def _write_json(path: Path, data) -> None:
    path.write_text(json.dumps(data, indent=1) + "\n")


class RunWriter:
    """Write a run directory atomically.

    Use as a context manager. The run is built by
    :func:`graspsense.modeling.base.outdirs.build_dir` (kind ``"render"``): ``dir`` is
    refused up front when it is a file, a folder of other things, or an earlier run
    without ``force``; files go to ``.NAME.partial-PID``; on a clean exit that is renamed
    to ``dir`` (an earlier run there kept as ``NAME.prev``), on an exception it is
    removed and nothing already at ``dir`` is touched.

    Parameters
    ----------
    directory : str or Path
    force : bool
        Replace an earlier render run at ``directory``.
    inside : bool
        Write straight into ``directory``, an empty folder that an enclosing atomic build
        owns (the closed loop's run), instead of building it.
    """

    def __init__(self, directory, force: bool = False, inside: bool = False):
        self.final = Path(directory)
        self.force, self.inside = force, inside
        self.tmp = self.final
        self._build = None
        self.built = None  # the BuiltDir: where an earlier run went, leftovers cleared
        self.camera: CameraModel | None = None
        self._frames: list = []

    def __enter__(self) -> RunWriter:
        from graspsense.modeling.base.outdirs import build_dir

        if not self.inside:
            self._build = build_dir(self.final, "render", force=self.force)
            self.built = self._build.__enter__()
            self.tmp = self.built.path
        (self.tmp / "frames").mkdir(parents=True, exist_ok=self.inside)
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            try:
                self._finish_frames()
            except BaseException as err:
                if self._build is not None:
                    self._build.__exit__(type(err), err, err.__traceback__)
                raise
        if self._build is not None:
            return bool(self._build.__exit__(exc_type, exc, tb))
        return False

    @property
    def path(self) -> Path:
        """Where files are being written (the temporary directory until the end)."""
        return self.tmp

    def add_frame(self, camera: CameraModel, frame: Frame, depth=None, mask=None) -> None:
        """Write one frame's image (and its ground-truth depth and mask if given)."""
        if self.camera is None:
            self.camera = camera
        elif not (np.allclose(camera.K, self.camera.K) and camera.width == self.camera.width
                  and camera.height == self.camera.height):
            raise ValueError("every frame of a run must share one camera model")
        img = np.asarray(frame.image)
        if img.shape != (camera.height, camera.width, 3) or img.dtype != np.uint8:
            raise ValueError(f"frame {frame.index}: image must be ({camera.height}, "
                             f"{camera.width}, 3) uint8, got {img.shape} {img.dtype}")
        X = check_pose(frame.X_WC, f"frame {frame.index} X_WC")
        name = f"{frame.index:04d}"
        _write_png(self.tmp / "frames" / f"{name}.png", img)
        self._frames.append({"index": int(frame.index), "file": f"frames/{name}.png",
                             "X_WC": X.tolist(), "t": float(frame.t)})
        gt = self.tmp / "ground_truth"
        if depth is not None:
            (gt / "depth").mkdir(parents=True, exist_ok=True)
            np.save(gt / "depth" / f"{name}.npy", np.asarray(depth, dtype=np.float32))
        if mask is not None:
            (gt / "masks").mkdir(parents=True, exist_ok=True)
            _write_png(gt / "masks" / f"{name}.png", np.asarray(mask, dtype=bool))

    def _finish_frames(self) -> None:
        if self.camera is None:
            return
        cam = self.camera
        _write_json(self.tmp / "frames.json", {
            "format": FRAMES_FORMAT, "width": cam.width, "height": cam.height,
            "K": cam.K.tolist(), "frames": self._frames})
        K = cam.K
        _write_json(self.tmp / "transforms.json", {
            "camera_angle_x": float(2 * np.arctan(cam.width / (2 * K[0, 0]))),
            "camera_angle_y": float(2 * np.arctan(cam.height / (2 * K[1, 1]))),
            "fl_x": float(K[0, 0]), "fl_y": float(K[1, 1]), "cx": float(K[0, 2]),
            "cy": float(K[1, 2]), "w": cam.width, "h": cam.height,
            "frames": [{"file_path": "./" + f["file"],
                        "transform_matrix": (np.array(f["X_WC"]) @ OPENGL_FROM_OPENCV).tolist()}
                       for f in self._frames]})

    def write_ground_truth(self, object_tris: np.ndarray, X_WO: np.ndarray) -> None:
        """The object mesh in its own frame and its pose in the world."""
        t = np.asarray(object_tris, dtype=np.float64)
        if t.ndim != 3 or t.shape[1:] != (3, 3):
            raise ValueError(f"object triangles must be (n, 3, 3), got {t.shape}")
        gt = self.tmp / "ground_truth"
        gt.mkdir(parents=True, exist_ok=True)
        lines = [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in t.reshape(-1, 3)]
        lines += [f"f {3 * i + 1} {3 * i + 2} {3 * i + 3}" for i in range(len(t))]
        (gt / "object.obj").write_text("\n".join(lines) + "\n")
        _write_json(self.tmp / RUN_FILES["pose"], {"X_WO": check_pose(X_WO, "X_WO").tolist()})

    def write_manifest(self, manifest: RunManifest) -> None:
        write_manifest(self.tmp, manifest)

    def write_json(self, name: str, data) -> None:
        _write_json(self.tmp / name, data)

    def add_background(self, index: int, image: np.ndarray) -> None:
        """The view ``index`` of the empty workcell (``background/NNNN.png``)."""
        (self.tmp / "background").mkdir(exist_ok=True)
        _write_png(self.tmp / "background" / f"{index:04d}.png", np.asarray(image))

    def write_touches(self, touches) -> None:
        """``touches.jsonl`` (see perception.dataset.touches)."""
        from graspsense.perception.dataset.touches import write_touches

        write_touches(self.tmp / "touches.jsonl", touches)


def _load_json(path: Path):
    from graspsense.modeling.base.checks import check_size, parse_json
    from graspsense.modeling.base.limits import JSON_BYTES

    if not path.is_file():
        raise ValueError(f"missing file {path}")
    check_size(path, JSON_BYTES, str(path))
    return parse_json(path.read_bytes(), str(path))


def read_frames(run_dir, load_images: bool = True) -> tuple[CameraModel, list[Frame]]:
    """Read ``frames.json`` and the images of a run directory."""
    run = Path(run_dir)
    path = run / "frames.json"
    d = _load_json(path)
    if not isinstance(d, dict):
        raise ValueError(f"{path}: must hold a JSON object")
    if d.get("format") != FRAMES_FORMAT:
        raise ValueError(f"{path}: unknown format version {d.get('format')!r}, expected "
                         f"{FRAMES_FORMAT!r}")
    for key in ("width", "height", "K", "frames"):
        if key not in d:
            raise ValueError(f"{path}: missing field '{key}'")
    cam = _camera(d["K"], d["width"], d["height"], path)
    _check_frames(d["frames"], path)
    frames = []
    for k, f in enumerate(d["frames"]):
        where = f"{path}: frames[{k}]"
        if not isinstance(f, dict):
            raise ValueError(f"{where}: expected an object, got {type(f).__name__}")
        for key in ("index", "file", "X_WC"):
            if key not in f:
                raise ValueError(f"{where}: missing field '{key}'")
        index = check_int(f["index"], f"{where}.index", 0, 10**6)
        file = inside(run, f["file"], f"{where}.file")
        X = check_pose(f["X_WC"], f"{where}.X_WC")
        t = check_number(f.get("t", 0.0), f"{where}.t")
        img = None
        if load_images:
            img = read_png(file, where)
            if img.shape != (cam.height, cam.width, 3):
                raise ValueError(f"{where}: image {f['file']} is {img.shape}, expected "
                                 f"({cam.height}, {cam.width}, 3): inconsistent intrinsics")
        frames.append(Frame(index, img, X, t))
    return cam, frames


def _check_frames(frames, path) -> None:
    """A file's ``frames``: a list of at most :data:`~graspsense.modeling.base.limits.FRAMES`."""
    from graspsense.modeling.base.limits import FRAMES

    if not isinstance(frames, list):
        raise ValueError(f"{path}: field 'frames': expected a list, got "
                         f"{type(frames).__name__}")
    if len(frames) > FRAMES:
        raise ValueError(f"{path}: {len(frames)} frames, over the limit of {FRAMES} "
                         "(graspsense.modeling.base.limits.FRAMES)")


def _camera(K, width, height, where) -> CameraModel:
    """A camera model from a file's ``K`` (3 x 3), ``width`` and ``height`` (pixels)."""
    from graspsense.modeling.base.limits import OPTIONS

    K = check_array(K, f"{where}: field 'K'", (3, 3))
    w = check_int(width, f"{where}: field 'width'", *OPTIONS["width"])
    h = check_int(height, f"{where}: field 'height'", *OPTIONS["height"])
    _check_K(K, w, h, f"{where}: field 'K'")
    return CameraModel(K, w, h)


def _check_K(K: np.ndarray, w: int, h: int, where: str) -> None:
    """Pinhole intrinsics: positive focal lengths up to 100 image widths, a principal
    point within a frame of the image, no skew, last row (0, 0, 1)."""
    fine = (K[1, 0] == 0 and K[0, 1] == 0 and np.array_equal(K[2], [0, 0, 1])
            and 0 < K[0, 0] <= 100 * w and 0 < K[1, 1] <= 100 * h
            and -w <= K[0, 2] <= 2 * w and -h <= K[1, 2] <= 2 * h)
    if not fine:
        raise ValueError(f"{where}: expected pinhole intrinsics [[fx, 0, cx], [0, fy, cy], "
                         "[0, 0, 1]] with 0 < fx, fy <= 100 image sizes and (cx, cy) near "
                         "the image")


def read_transforms(path, load_images: bool = True) -> tuple[CameraModel, list[Frame]]:
    """Read a NeRF-style ``transforms.json`` (ours or another tool's).

    Intrinsics come from ``fl_x``/``fl_y``/``cx``/``cy`` when present, else from
    ``camera_angle_x`` (and ``camera_angle_y``) with the principal point at the centre;
    the size from ``w``/``h`` or the first image. ``file_path`` may omit ``.png``.
    """
    path = Path(path)
    d = _load_json(path)
    if not isinstance(d, dict) or not isinstance(d.get("frames"), list) or not d["frames"]:
        raise ValueError(f"{path}: needs a non-empty 'frames' list")
    _check_frames(d["frames"], path)
    if "camera_angle_x" not in d and "fl_x" not in d:
        raise ValueError(f"{path}: missing field 'camera_angle_x' (or 'fl_x')")
    base = path.parent

    def image_path(k: int) -> Path:
        f = d["frames"][k]
        if not isinstance(f, dict) or "file_path" not in f or "transform_matrix" not in f:
            raise ValueError(f"{path}: frames[{k}]: needs 'file_path' and 'transform_matrix'")
        p = inside(base, f["file_path"], f"{path}: frames[{k}].file_path")
        return p if p.suffix else p.with_suffix(".png")

    def num(key, default=None):
        return check_number(d[key], f"{path}: field '{key}'", 1e-9) if key in d else default

    w, h = d.get("w"), d.get("h")
    first = None
    if w is None or h is None:
        first = read_png(image_path(0), f"{path}: frames[0]")
        h, w = first.shape[:2]
    cam0 = _camera(np.eye(3), w, h, path)
    w, h = cam0.width, cam0.height
    fx = num("fl_x") or 0.5 * w / np.tan(0.5 * check_number(
        d.get("camera_angle_x"), f"{path}: field 'camera_angle_x'", 1e-6, np.pi - 1e-6))
    for key in ("camera_angle_x", "camera_angle_y"):  # checked even where fl_* decide
        if key in d:
            check_number(d[key], f"{path}: field '{key}'", 1e-6, np.pi - 1e-6)
    fy = num("fl_y") or (0.5 * h / np.tan(0.5 * d["camera_angle_y"])
                         if "camera_angle_y" in d else fx)
    K = np.array([[fx, 0, num("cx", w / 2)], [0, fy, num("cy", h / 2)], [0, 0, 1.0]])
    _check_K(K, w, h, f"{path}: the intrinsics")
    cam = CameraModel(K, w, h)
    frames = []
    for k, f in enumerate(d["frames"]):
        where = f"{path}: frames[{k}]"
        file = image_path(k)
        X_gl = check_pose(f["transform_matrix"], f"{where}.transform_matrix")
        X = X_gl @ OPENGL_FROM_OPENCV  # the diagonal is its own inverse
        img = None
        if load_images:
            img = first if (k == 0 and first is not None) else read_png(file, where)
            if img.ndim == 2:
                img = np.repeat(img[..., None], 3, axis=2)
        frames.append(Frame(k, img, X, check_number(f.get("time", k), f"{where}.time")))
    return cam, frames


def read_background(run_dir, index: int) -> np.ndarray:
    """The background plate of view ``index`` (H, W, 3) uint8."""
    return read_png(Path(run_dir) / "background" / f"{index:04d}.png")


def write_manifest(run_dir, manifest: RunManifest) -> Path:
    """Write ``run.json`` (always the current version, :data:`RUN_FORMAT`), atomically."""
    from graspsense.modeling.base.files import write_json

    return write_json(Path(run_dir) / RUN_FILES["manifest"], {
        "format": RUN_FORMAT, "kind": manifest.kind, "object": manifest.object,
        "seed": manifest.seed, "config": manifest.config, "versions": manifest.versions,
        "metrics": manifest.metrics}, indent=1)


def manifest_version(d, path) -> tuple[str, str]:
    """The format and the kind of a parsed ``run.json`` ``d`` (read from ``path``).

    Raises
    ------
    ValueError
        ``{path}: unknown format version: format X is not one ...``, or a
        kind that is neither ``render`` nor ``explore``.
    """
    got = d.get("format") if isinstance(d, dict) else None
    if got not in _RUN_FORMATS_READ:
        raise ValueError(f"{path}: unknown format version: format {got!r} is not one this "
                         f"version of graspsense reads "
                         f"({', '.join(map(repr, _RUN_FORMATS_READ))})")
    kind = d.get("kind", _RUN_FORMATS_READ[got])
    if kind is None:
        raise ValueError(f"{path}: missing field 'kind'")
    if kind not in ("render", "explore"):
        raise ValueError(f"{path}: field 'kind' must be 'render' or 'explore', got {kind!r}")
    return got, kind


def read_manifest(run_dir) -> RunManifest:
    """Read ``run.json`` of any version this module reads (module doc).

    Raises
    ------
    ValueError
        Naming the file and the version found against the versions read, or the field
        that is missing or of the wrong type.
    """
    path = Path(run_dir) / RUN_FILES["manifest"]
    d = _load_json(path)
    got, kind = manifest_version(d, path)
    for key in ("object", "seed"):
        if key not in d:
            raise ValueError(f"{path}: missing field '{key}'")
    fields = {k: d.get(k, {}) for k in ("config", "versions", "metrics")}
    for k, v in fields.items():
        if not isinstance(v, dict):
            raise ValueError(f"{path}: field '{k}' must be a JSON object")
    try:
        seed = int(d["seed"])
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{path}: field 'seed' must be a whole number") from exc
    return RunManifest(str(d["object"]), seed, **fields, format=got, kind=kind)


def read_pose(run_dir) -> np.ndarray:
    """The object's pose ``X_WO`` (4, 4) from ``ground_truth/pose.json``."""
    path = Path(run_dir) / RUN_FILES["pose"]
    pose = _load_json(path)
    if not isinstance(pose, dict) or "X_WO" not in pose:
        raise ValueError(f"{path}: missing field 'X_WO'")
    return check_pose(pose["X_WO"], f"{path}: X_WO")


def read_ground_truth(run_dir) -> dict:
    """Object triangles (n, 3, 3), X_WO, and per-frame depth and mask readers."""
    gt = Path(run_dir) / RUN_FILES["ground_truth"]
    X_WO = read_pose(run_dir)
    obj = gt / "object.obj"
    if not obj.is_file():
        raise ValueError(f"missing file {obj}")
    verts, faces = [], []
    for line in obj.read_text().splitlines():
        if line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            faces.append([int(x.split("/")[0]) - 1 for x in line.split()[1:4]])
    tris = np.asarray(verts)[np.asarray(faces)]

    def depth(i: int) -> np.ndarray:
        p = gt / "depth" / f"{i:04d}.npy"
        if not p.is_file():
            raise ValueError(f"missing file {p}")
        return np.load(p)

    def mask(i: int) -> np.ndarray:
        return read_png(gt / "masks" / f"{i:04d}.png") > 0

    return {"triangles": tris, "X_WO": X_WO, "depth": depth, "mask": mask}
