"""The closed loop: the exploration agent, its worlds (the live workcell, a recorded run),
the run recorder, explore and replay, the report, sweeps and the loop benchmark.
"""
