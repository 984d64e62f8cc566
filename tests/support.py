"""What several test files share (the suite's ``pythonpath`` has this folder): the
closed-loop settings and running the command line in-process."""

#: The small exploration settings of the end-to-end tests (8 views at 480 x 360, a budget
#: of 3 probes): the closed loop in seconds per run.
LOOP_SETTINGS = {"touches": 3, "views": 8, "size": [480, 360], "report": True}
LOOP_OBJECTS = ("cube", "box:0.1,0.06,0.04")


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
