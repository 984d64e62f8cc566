"""The simulated workcell (pybullet, DIRECT mode): object catalogue, camera path and
renderer, tactile probe, multifingered hand, grasp execution and physics trials, recording.

Nothing lives here yet; the workcell issue fills it.
"""
