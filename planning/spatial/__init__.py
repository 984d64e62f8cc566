"""Spatial grasp planning: the problem on a triangle surface, Contact Geometry over (u, v),
the hand's reach and refinements (manipulability, PKA), the state machine, A* and the
sampling baseline, regrasp, figures and the grasp benchmark.
"""
