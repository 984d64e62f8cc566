"""modeling.base.exports: package names resolved on first use."""

import subprocess
import sys

import pytest


def test_names_resolve_lazily_and_unknown_names_fail():
    import graspsense.modeling as m

    assert "make_contour" in m.__all__ and "make_contour" in dir(m)
    from graspsense.modeling.planar.contours import make_contour

    assert m.make_contour is make_contour
    with pytest.raises(AttributeError, match="has no attribute 'nothing'"):
        m.nothing  # noqa: B018


def test_the_floor_alone_does_not_import_the_packages():
    code = ("import sys, graspsense.modeling.base.geometry; "
            "print(sorted(m for m in sys.modules if m.startswith('graspsense.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert "graspsense.modeling.spatial" not in out and "graspsense.perception" not in out
