"""Smooth surfaces from apparent contours: the silhouette's outline in successive views,
matched along epipolar planes, gives surface points, normals and radii of curvature
(Giblin-Weiss under perspective; docs/design.md, *Apparent contours*).
"""
