"""Silhouettes from the known background, the visual hull, and its surface as triangles
for what lines and faces do not cover.
"""
