"""One worked example per command, shown at the end of its ``--help``.

Keyed by the command words after ``graspsense`` (``"sim render"``). The suite parses
every example with the real parser, so an example that names an option the command does
not have, or a value it refuses, fails there and not in front of a user.
"""

from __future__ import annotations

__all__ = ["EXAMPLES"]

EXAMPLES = {
    "": ["graspsense explore                      # the main job on the 6 cm cube",
         "graspsense explore --object random:150 --touches 4",
         "graspsense view runs/cube-0              # the final model in 3-D"],
    "force-model": "graspsense force-model --shape square --samples 64 --harmonics 8 "
                   "--plot fm.png",
    "policy": "graspsense policy --shape square --fixed 0 --harmonics 1 --plot policy.png",
    "plan": "graspsense plan --shape lshape --contacts 4 --task hypercube "
            "--inaccessible 0:1.5 --plot plan.png",
    "regrasp": "graspsense regrasp --shape square --contact friction "
               "--tasks 'hypercube;+mz' --plot regrasp.png",
    "demo-planar": "graspsense demo-planar --out runs/demo-planar",
    "fixture": "graspsense fixture --object lshape --touches 20 --out fx",
    "model": "graspsense model --patches fx/patches.npz --touches fx/touches.jsonl "
             "--truth fx/ground_truth.obj --param prism --harmonics 8x8 --out refined",
    "objects": "graspsense objects --json",
    "sim": "graspsense sim render --object lshape --views 12 --out runs/lshape",
    "sim render": "graspsense sim render --object lshape --views 12 --size 640x480 "
                  "--out runs/lshape",
    "sim probe": "graspsense sim probe --object cube --origin 0.2,0,0.03 --toward 0,0,0.03",
    "sim trial": "graspsense sim trial --object cube --grasp grasp.json --out trial",
    "grasp": "graspsense grasp --object cylinder --seed 0 --out runs/grasp-cylinder",
    "perceive": "graspsense perceive runs/lshape --out perceived",
    "bench": ["graspsense bench planar --seeds 10 --out bench.json --plot bench.png",
              "graspsense bench novel --workers 2 --out bench_novel.json",
              "graspsense bench touch --count 6 --touch-rules local --out bench_touch.json"],
    "explore": ["graspsense explore --object lshape --touches 6 --seed 2",
                "graspsense explore --object random:150 --policy random --out runs/r150"],
    "replay": "graspsense replay runs/cube-0 --out runs/cube-0-replay",
    "sweep": "graspsense sweep --objects cube,ngon:6 --seeds 3 --policy task,random "
             "--workers 2 --out runs/sweep",
    "view": "graspsense view runs/cube-0 --step 3",
    "clean": "graspsense clean runs --dry-run",
}
