"""Spatial object models: the uncertain triangle-patch model, touch integration and
visual cones, surface coordinates, spatial contact models and the 3-D force model with
its incremental updates.
"""
