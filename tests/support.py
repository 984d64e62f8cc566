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
