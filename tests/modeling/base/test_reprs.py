"""modeling.base.reprs: one-line reprs of result dataclasses."""

from dataclasses import dataclass, field

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from graspsense.modeling.base.reprs import brief, short_repr


@dataclass
class _Result:
    __repr__ = short_repr

    us: np.ndarray
    goal: bool
    steps: int
    time_s: float
    trace: list
    name: str = "behaviours"
    table: dict = field(default_factory=dict)
    hidden: list = field(default_factory=list, repr=False)


def test_a_result_reads_in_one_line():
    r = _Result(np.array([0.5, 1.25, 2.0]), True, 12, 0.0123456, [{"step": k} for k in range(500)],
                table={"a": 1, "b": 2}, hidden=[1, 2, 3])
    assert repr(r) == ("_Result(us=[0.5, 1.25, 2], goal=True, steps=12, time_s=0.01235, "
                       "trace=[500 items], name='behaviours', table={2 keys})")


def test_brief_values():
    assert brief(None) == "None" and brief(np.bool_(False)) == "False"
    assert brief(np.int64(7)) == "7" and brief(np.float32(0.1)) == "0.1"
    assert brief(np.zeros((100, 3, 3))) == "array(100, 3, 3)"
    assert brief(np.array(["a", "b"])) == "array(2,)"  # not numbers: the shape only
    assert brief("x" * 50) == repr("x" * 37 + "...")
    assert brief([1, 2.5, "a"]) == "[1, 2.5, 'a']" and brief([[1], [2]]) == "[2 items]"
    assert brief(object()) == "object(...)"


@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=3000),
       st.text(max_size=3000))
def test_a_repr_stays_short_whatever_the_result_holds(xs, text):
    r = _Result(np.asarray(xs), False, len(xs), 1.0, xs, name=text)
    s = repr(r)
    # six numbers of at most 10 characters, a name of at most 40 characters (4 each when
    # escaped), and the fixed text: under 400 whatever the sizes
    assert len(s) < 400
    assert f"trace=[{len(xs)} items]" in s if len(xs) > 4 else "trace=[" in s
