"""sim.trial: the physics trial tells force-closure grasps from bad ones.

Hand-derived grasps on catalogue objects (object frame, base at z = 0; n_O inward):
good grasps oppose a contact on one side by two on the opposite side (force closure with
friction); bad ones put every finger on one side, or two fingers on one face and the
third on the adjacent face (nothing pushes back).
"""

import json

import numpy as np
import pytest

from sim.trial import UnreachableGrasp, read_grasp, run_trial

GOOD = {
    "cube": (np.array([[0.03, 0, 0.03], [-0.03, 0.012, 0.03], [-0.03, -0.012, 0.03]]),
             np.array([[-1.0, 0, 0], [1, 0, 0], [1, 0, 0]])),
    "box:0.1,0.06,0.04": (np.array([[0, 0.03, 0.02], [0.015, -0.03, 0.02],
                                    [-0.015, -0.03, 0.02]]),
                          np.array([[0, -1.0, 0], [0, 1, 0], [0, 1, 0]])),
    # three faces of the 10 cm square prism at 0, 120, 240 degrees: the two side contacts'
    # friction (mu 0.8) balances the first one's push
    "square": (np.array([[0.05, 0, 0.03], [-0.0289, 0.05, 0.03], [-0.0289, -0.05, 0.03]]),
               np.array([[-1.0, 0, 0], [0, -1, 0], [0, 1, 0]])),
    "cylinder": (np.c_[0.04 * np.cos(np.radians([0, 120, 240])),
                       0.04 * np.sin(np.radians([0, 120, 240])), np.full(3, 0.04)],
                 -np.c_[np.cos(np.radians([0, 120, 240])), np.sin(np.radians([0, 120, 240])),
                        np.zeros(3)]),
}
BAD = {
    "cube one side": ("cube", np.array([[0.03, -0.015, 0.03], [0.03, 0, 0.03],
                                        [0.03, 0.015, 0.03]]), np.array([[-1.0, 0, 0]] * 3)),
    "cube two on a face": ("cube", np.array([[0.03, -0.012, 0.03], [0.03, 0.012, 0.03],
                                             [0, 0.03, 0.03]]),
                           np.array([[-1.0, 0, 0], [-1, 0, 0], [0, -1, 0]])),
    "cylinder one side": ("cylinder", np.c_[0.04 * np.cos(np.radians([-20, 0, 20])),
                                            0.04 * np.sin(np.radians([-20, 0, 20])),
                                            np.full(3, 0.04)],
                          -np.c_[np.cos(np.radians([-20, 0, 20])),
                                 np.sin(np.radians([-20, 0, 20])), np.zeros(3)]),
}


@pytest.mark.slow
@pytest.mark.parametrize("obj", list(GOOD))
def test_force_closure_grasps_hold(obj):
    p, n = GOOD[obj]
    r = run_trial(obj, p, n)
    assert r.held, (obj, r.max_displacement_m, r.max_rotation_deg)
    assert [ph["phase"] for ph in r.phases][:2] == ["close", "hold"]
    assert len(r.phases) == 8 and r.phases[-1]["tip_contacts_mean"] >= 2


@pytest.mark.slow
@pytest.mark.parametrize("name", list(BAD))
def test_bad_grasps_do_not_hold(name):
    obj, p, n = BAD[name]
    r = run_trial(obj, p, n)
    assert not r.held and r.max_displacement_m > 0.02


def test_unreachable_grasps_are_refused():
    p = np.array([[0.0, 0.0, 0.5], [0.3, 0, 0.0]])
    n = np.array([[0, 0, -1.0], [-1.0, 0, 0]])
    with pytest.raises(UnreachableGrasp, match="cannot reach contact"):
        run_trial("cube", p, n)
    with pytest.raises(ValueError, match="4 contacts but the hand has 3 fingers"):
        run_trial("cube", np.zeros((4, 3)), np.tile([0, 0, -1.0], (4, 1)))


def test_grasp_file(tmp_path):
    f = tmp_path / "g.json"
    f.write_text(json.dumps({"contacts": [{"p_O": [0.03, 0, 0.03], "n_O": [-2, 0, 0]}]}))
    p, n = read_grasp(f)
    np.testing.assert_allclose(n, [[-1, 0, 0]])
    for content, match in [({"contacts": []}, "non-empty"),
                           ({"contacts": [{"p_O": [0, 0]}]}, "numeric 'p_O' and 'n_O'"),
                           ({"contacts": [{"p_O": [0, 0], "n_O": [0, 0, 1]}]}, "3 finite"),
                           ({"contacts": [{"p_O": [0, 0, 0], "n_O": [0, 0, 0]}]}, "zero vector")]:
        f.write_text(json.dumps(content))
        with pytest.raises(ValueError, match=match):
            read_grasp(f)
    f.write_text("{")
    with pytest.raises(ValueError, match="not valid JSON"):
        read_grasp(f)
