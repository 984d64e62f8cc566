"""Explore an object, read what happened, and look at the model.

    python docs/examples/explore_and_look.py [OUT]

Runs the main job (sense, model, touch, plan, trial) on the catalogue's 6 cm cube with a
small camera budget, prints the run's headline and its main figures, and writes the
interactive 3-D page. OUT defaults to runs/example-cube (an earlier one is replaced).
"""

import sys

from graspsense.planning.loop import AgentConfig, explore, headline, load_scene

out = sys.argv[1] if len(sys.argv) > 1 else "runs/example-cube"
summary = explore("cube", out=out, views=8, seed=0, size=(320, 240),
                  config=AgentConfig(touches=2), force=True)
print(headline(summary))
print(f"held: {summary['held']}, probe touches: {summary['touches_used']}, "
      f"why touching stopped: {summary['stop_reason']}")
print(f"model error (Chamfer): {summary['chamfer_before_m'] * 1e3:.2f} mm before touch, "
      f"{summary['chamfer_after_m'] * 1e3:.2f} mm after")
scene = load_scene(out)  # the final model, the touches, the grasp contacts, the truth
print(scene)
print(f"report: {summary['report']}, 3-D view: {out}/view.html")
