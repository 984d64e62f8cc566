"""Lines: segments in each image, epipolar matching between views, and 3-D lines from
consistent tracks.
"""
