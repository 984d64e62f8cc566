"""sim.object_sets: pybullet_data's meshes as objects, and the fixed development and
held-out split."""

import numpy as np
import pytest

from graspsense.sim import object_sets as S


def test_the_split_is_fixed_and_disjoint():
    assert len(S.DEVELOPMENT) == 900 and S.DEVELOPMENT[0] == "random:100"
    assert S.DEVELOPMENT[-1] == "random:999"
    assert set(S.DEVELOPMENT).isdisjoint(S.HELD_OUT)
    assert {f"random:{i:03d}" for i in range(100)} <= set(S.HELD_OUT)
    assert {"mug", "lego", "stone", "teddy", "jenga"} <= set(S.HELD_OUT)


def test_development_sample_is_seeded_and_never_held_out():
    a, b = S.development_sample(40, 0), S.development_sample(40, 0)
    assert a == b and len(set(a)) == 40 and list(a) == sorted(a)
    assert S.development_sample(40, 1) != a
    assert not any(S.is_held_out(o) for o in a)


@pytest.mark.parametrize("spec, held", [("random:000", True), ("random:99@0.1", True),
                                        ("random:100", False), ("mug@0.1", True),
                                        ("toys:prism", True), ("cube", False),
                                        ("random:x", False)])
def test_is_held_out(spec, held):
    assert S.is_held_out(spec) is held


@pytest.mark.parametrize("n, match", [(0, "1 to 900 objects, not 0"),
                                      (901, "1 to 900 objects, not 901")])
def test_bad_sample_sizes(n, match):
    with pytest.raises(ValueError, match=match):
        S.development_sample(n)


@pytest.mark.parametrize("index", [-1, 1000])
def test_random_path_range(index):
    with pytest.raises(ValueError, match=f"000 to 999, not {index}"):
        S.random_path(index)


def test_every_named_mesh_exists():
    for rel in S.DATA_MESHES.values():
        assert (S.data_path() / rel).is_file(), rel


def _urdf(tmp_path, body: str):
    p = tmp_path / "o.urdf"
    p.write_text(f"<robot name='o'><link name='l'>{body}</link></robot>")
    return p


def test_urdf_scale_and_rpy_applied(tmp_path):
    """A box mesh scaled (2, 1, 1) and turned 90 degrees about z: its x extent becomes
    its y extent (by hand: Rz(90) maps x to y)."""
    from graspsense.modeling.base.files import write_obj
    from graspsense.modeling.meshes import box_mesh

    write_obj(tmp_path / "b.obj", box_mesh((0.01, 0.02, 0.03)))
    p = _urdf(tmp_path, "<visual><origin rpy='0 0 1.5707963267948966' xyz='0 0 0.5'/>"
                        "<geometry><mesh filename='b.obj' scale='2 1 1'/></geometry></visual>")
    v = S.urdf_triangles(p).reshape(-1, 3)
    assert np.ptp(v, axis=0) == pytest.approx([0.02, 0.02, 0.03])
    assert v[:, 2].min() == pytest.approx(0.5)  # box_mesh's base is at z = 0, moved up


@pytest.mark.parametrize("body, match", [
    ("", "has no visual mesh"),
    ("<visual><geometry><box size='1 1 1'/></geometry></visual>", "has no visual mesh"),
    ("<visual><geometry><mesh filename='b.obj' scale='1 1'/></geometry></visual>",
     "expected 3 finite numbers"),
    ("<visual><origin rpy='a b c'/><geometry><mesh filename='b.obj'/></geometry></visual>",
     "is not 3 numbers"),
    ("<visual><geometry><mesh filename='missing.obj'/></geometry></visual>",
     "does not exist"),
])
def test_bad_urdfs(tmp_path, body, match):
    with pytest.raises(ValueError, match=match):
        S.urdf_triangles(_urdf(tmp_path, body))


def test_urdf_not_xml_or_missing(tmp_path):
    p = tmp_path / "x.urdf"
    p.write_text("<robot")
    with pytest.raises(ValueError, match="is not XML"):
        S.urdf_triangles(p)
    with pytest.raises(ValueError, match="does not exist"):
        S.urdf_triangles(tmp_path / "none.urdf")
