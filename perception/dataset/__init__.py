"""The sensor streams on disk: camera models, frames and their poses, background plates,
touches, NeRF-style transforms and ground truth, and the run directory that holds them.
"""
