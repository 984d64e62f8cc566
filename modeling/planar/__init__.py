"""Planar object models: contours, contact models and their force diagrams as Fourier
series over the surface coordinate.
"""
