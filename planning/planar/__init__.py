"""Planar grasp planning: the problem on a contour, the behaviours (Contact Geometry,
Pregrasp), their state machine, A* as the baseline, migration policies, regrasp, figures
and the planar benchmark.
"""
