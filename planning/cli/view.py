"""The view command: a run's model in 3-D, in Open3D's window where there is a display,
and always as an interactive offline page (``view.html``) in the run."""

from __future__ import annotations

import os
from pathlib import Path

from graspsense.planning.cli.common import Bounded, _emit


def cmd_view(args):
    from graspsense.planning.loop.viewer import load_scene, write_view_html

    scene = load_scene(args.run, args.step)
    out = Path(args.out) if args.out else Path(args.run) / "view.html"
    if out.suffix.lower() != ".html":
        raise ValueError(f"--out must name an .html file, got '{out}'")
    if out.is_dir():
        raise ValueError(f"--out {out} is a folder; name the .html file to write")
    write_view_html(scene, out)
    window = bool(os.environ.get("DISPLAY")) and not args.no_window
    payload = {"page": str(out), "step": scene.step, "steps": scene.steps,
               "patches": len(scene.triangles_W), "probes": len(scene.probes_W),
               "contacts": len(scene.contacts_W), "truth": scene.truth_W is not None,
               "window": window}
    _emit(args, payload, f"{scene!r}\n  interactive page: {out}"
          + ("\n  opening Open3D's viewer (close it to return)" if window else ""))
    if window:  # pragma: no cover - needs a display
        from graspsense.planning.loop.viewer import show_window

        show_window(scene)


def add_parsers(sub) -> None:
    """Add the subcommand view to the subparsers ``sub``."""
    v = sub.add_parser("view", help="look at a run's model in 3-D: the patch model, the "
                                    "touches, the grasp contacts and the true mesh")
    v.add_argument("run", help="the folder of a 'graspsense explore' run")
    v.add_argument("--step", type=Bounded("view_step"), default=None,
                   help="model step to show: 0 is vision's, k the model after k touches "
                        "and grasp contacts (default: the last)")
    v.add_argument("--out", help="the page to write (default RUN/view.html)")
    v.add_argument("--no-window", action="store_true",
                   help="only write the page, even where there is a display")
    v.add_argument("--json", action="store_true")
    v.set_defaults(func=cmd_view)
