"""Short reprs for result dataclasses: one line a person can read at a prompt, not the
whole trace.

``short_repr`` gives ``Name(field=value, ...)`` with every value summarised: numbers to
four significant digits, small arrays written out and larger ones as their shape, lists
and dicts as their length, other objects by their class. A result class opts in with
``__repr__ = short_repr`` in its body (``dataclass`` keeps a ``__repr__`` it finds
there).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["short_repr", "brief"]

#: arrays of at most this many numbers are written out
_SMALL = 6
#: strings longer than this are cut
_TEXT = 40


def brief(value) -> str:
    """One value, summarised (module doc)."""
    if value is None or isinstance(value, (bool, np.bool_)):
        return repr(None if value is None else bool(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.4g}"
    if isinstance(value, str):
        return repr(value if len(value) <= _TEXT else value[: _TEXT - 3] + "...")
    if isinstance(value, np.ndarray):
        if value.size <= _SMALL and value.dtype.kind in "biuf":
            return "[" + ", ".join(brief(x) for x in value.reshape(-1).tolist()) + "]"
        return f"array{value.shape}"
    if isinstance(value, (list, tuple)):
        if len(value) <= 4 and all(isinstance(x, (int, float, bool, str, type(None)))
                                   for x in value):
            return "[" + ", ".join(brief(x) for x in value) + "]"
        return f"[{len(value)} items]"
    if isinstance(value, dict):
        return f"{{{len(value)} keys}}"
    return f"{type(value).__name__}(...)"


def short_repr(obj) -> str:
    """``Name(field=value, ...)`` of the dataclass instance ``obj``, each value
    :func:`brief`; fields declared with ``repr=False`` are left out."""
    parts = [f"{f.name}={brief(getattr(obj, f.name))}"
             for f in dataclasses.fields(obj) if f.repr]
    return f"{type(obj).__name__}({', '.join(parts)})"
