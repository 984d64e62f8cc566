"""Settings the closed-loop tests share (the suite's ``pythonpath`` has this folder)."""

#: The small exploration settings of the end-to-end tests (8 views at 480 x 360, a budget
#: of 3 probes): the closed loop in seconds per run.
LOOP_SETTINGS = {"touches": 3, "views": 8, "size": [480, 360], "report": True}
LOOP_OBJECTS = ("cube", "box:0.1,0.06,0.04")
