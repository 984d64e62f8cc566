"""The floor: geometry (triangles, rays, polygons, transforms, surface sampling), files
(atomic writes, strict JSON, jsonl, npz), figures' file handling and the tolerances.

Every package of graspsense may import it; it imports nothing of graspsense.
"""
