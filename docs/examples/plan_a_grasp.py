"""Plan a grasp for the three-fingered hand on a known shape, without the camera.

    python docs/examples/plan_a_grasp.py [OBJECT]

Builds the planning problem on the object's true mesh (OBJECT defaults to the 10 x 6 x
4 cm box; any name of `graspsense objects`), plans with the wrench-space behaviours and
prints the grasp: its contacts in the object frame, whether it covers and is sufficient
for the task, and its quality.
"""

import sys

import numpy as np

from graspsense.modeling.hand import HandSpec
from graspsense.planning.spatial import SpatialScenario, plan_spatial_grasp
from graspsense.sim.objects import make_object

obj = make_object(sys.argv[1] if len(sys.argv) > 1 else "box:0.1,0.06,0.04")
hand = HandSpec(fingers=3)
problem = SpatialScenario.for_hand(hand, contact="friction", mu=0.5, task="hypercube",
                                   param=obj.param).problem(obj.triangles)
grasp = plan_spatial_grasp(problem, hand, "behaviours", seed=0)
q = grasp.quality
print(f"{obj.name}: covered {q.covered}, sufficient {q.sufficient}, epsilon {q.epsilon:.3f}, "
      f"reachable {grasp.reach is not None and grasp.reach.reachable}, "
      f"planned in {grasp.plan_s:.2f} s")
for j, (p, n) in enumerate(zip(grasp.points, grasp.normals, strict=True)):
    print(f"  contact {j + 1}: at {np.round(p * 1e3, 1)} mm, inward normal {np.round(n, 2)}")
