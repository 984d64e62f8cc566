"""The run recorder: the agent's steps, touches, plans and models written into a run
directory, or, replaying, compared with a recorded run's step by step (the first step
that differs raises :class:`~graspsense.planning.loop.agent.Divergence`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import append_jsonl, clean_json, read_jsonl
from graspsense.planning.loop.agent import Divergence

__all__ = ["RunRecorder", "same_numbers", "REPLAY_TOL"]


#: Relative and absolute tolerance of a replay's numbers against the recorded ones.
REPLAY_TOL = 1e-7


def same_numbers(a, b, tol=REPLAY_TOL) -> bool:
    """Whether a replayed value equals the recorded one: arrays of the same shape within
    ``tol`` (relative and absolute; complex ones too, such as the force model's Fourier
    coefficients), anything else exactly."""
    try:
        a, b = np.asarray(a), np.asarray(b)
    except (ValueError, TypeError):  # ragged lists: compared as they are
        return a == b
    if a.dtype.kind not in "biufc" or b.dtype.kind not in "biufc":
        return bool(np.array_equal(a, b))
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=tol, atol=tol))


#: a step's fields that are the machine's, not the run's (times), never compared
_MACHINE_KEYS = frozenset({"info", "timings"})


def _same_value(a, b) -> bool:
    """A recorded step's value against the replay's: numbers (and lists of them) within
    1e-6, dicts key by key, anything else exactly (bool is not a number here)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same_value(a[k], b[k]) for k in a)
    numeric = (int, float)
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return a == b and type(a) is type(b)
    if isinstance(a, numeric) and isinstance(b, numeric) or (isinstance(a, list) and
                                                             isinstance(b, list)):
        if isinstance(a, list) and (_has_nonnumber(a) or _has_nonnumber(b)):
            return len(a) == len(b) and all(_same_value(x, y) for x, y in zip(a, b,
                                                                              strict=True))
        return same_numbers(a, b, 1e-6)
    return a == b


def _has_nonnumber(v) -> bool:
    if isinstance(v, list):
        return any(_has_nonnumber(x) for x in v)
    return isinstance(v, bool) or not isinstance(v, int | float)


def _short(v) -> str:
    r = repr(v)
    return r if len(r) <= 80 else r[:77] + "..."


def _recorded_steps(path) -> list:
    """A recorded run's ``steps.jsonl``: one JSON object per line, each with its
    ``step`` number in order.

    Raises
    ------
    ValueError
        ``{path}:{line}: ...`` naming what is wrong.
    """
    steps = read_jsonl(path)
    for k, e in enumerate(steps):
        if not isinstance(e, dict):
            raise ValueError(f"{path}:{k + 1}: each step must be a JSON object, got "
                             f"{type(e).__name__}")
        if e.get("step") != k or isinstance(e.get("step"), bool):
            raise ValueError(f"{path}:{k + 1}: expected step {k}, got {e.get('step')!r:.40}")
        if not isinstance(e.get("kind"), str):
            raise ValueError(f"{path}:{k + 1}: field 'kind' must be a string")
    return steps


class RunRecorder:
    """Writes the agent's steps into a run directory; with ``check`` (a recorded run), it
    compares each step with that run's instead and raises :class:`Divergence` at the
    first that differs."""

    def __init__(self, run_dir: Path, check: Path | None = None):
        self.dir = Path(run_dir)
        self.check = None if check is None else Path(check)
        self._rec_steps = None if check is None else _recorded_steps(self.check / "steps.jsonl")
        self.plans: list = []
        self.touch_log: list = []
        self.trials: list = []
        self.models: dict = {}

    # model after each update
    def model(self, k, patches, force):
        path = self.dir / "model" / f"step_{k:03d}.npz"
        arrays = {"triangles": patches.triangles, "normals": patches.normals,
                  "uncertainty": patches.uncertainty, "tilt": patches.tilt,
                  "provenance": patches.provenance, "ids": patches.ids, "F": force.F}
        self.models[k] = patches.copy()
        if self.check is not None:
            ref = self.check / "model" / f"step_{k:03d}.npz"
            if not ref.exists():
                raise Divergence(f"model step {k}: the run has no recorded model there")
            from graspsense.modeling.base.checks import load_npz

            r = load_npz(ref, "recorded model")
            for name, a in arrays.items():
                if name not in r:
                    raise Divergence(f"model step {k}: the recorded model has no '{name}'")
                if not same_numbers(r[name], a):
                    what = "vision" if k == 0 else f"touch {k - 1}"
                    diff = "shape" if np.shape(r[name]) != np.shape(a) else \
                        f"{float(np.max(np.abs(np.asarray(r[name]) - a))):.3g}"
                    raise Divergence(f"model step {k} (after {what}): '{name}' differs "
                                     f"from the recorded model ({diff})")
        from graspsense.modeling.base.files import save_npz

        save_npz(path, **arrays)

    def touch(self, k, touch, update):
        d = touch.to_json()
        d["index"] = k
        d["frame"] = "world"
        if update is not None:
            d.update(rule=update.kind, consistent=update.consistent, removed=update.removed,
                     added=update.added, modified=update.modified, carved=update.carved)
        self.touch_log.append(d)
        append_jsonl(self.dir / "touches.jsonl", d)

    def plan(self, r, plan, summary):
        self.plans.append(summary)
        for e in plan.trace:
            append_jsonl(self.dir / "plan.jsonl", dict(e, round=r))

    def trial(self, k, trial):
        self.trials.append(trial)

    def step(self, entry):
        entry = clean_json(entry)
        if self._rec_steps is not None:
            i = entry["step"]
            if i >= len(self._rec_steps):
                raise Divergence(f"step {i} ({entry['kind']}): the run recorded only "
                                 f"{len(self._rec_steps)} steps")
            ref = self._rec_steps[i]
            for key in sorted(set(ref) | set(entry)):
                if key in _MACHINE_KEYS or key.endswith("_s"):
                    continue
                a, b = ref.get(key), entry.get(key)
                if not _same_value(a, b):
                    what = entry["kind"] + (f" {entry['touch']}" if "touch" in entry else "")
                    raise Divergence(f"step {i} ({what}): '{key}' is {_short(b)} in the "
                                     f"replay but {_short(a)} in the run")
        # timings are not part of the comparison (they are the machine's, not the run's)
        append_jsonl(self.dir / "steps.jsonl", entry)
