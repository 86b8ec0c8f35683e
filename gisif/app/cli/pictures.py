"""``gisif render`` and ``view``: headless pictures and the interactive viewer."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from ...errors import ParameterError
from ..camera import UPS, VIEWS
from .arguments import add_shape_options, command, integer
from .outputs import claim_outputs, finish, say

#: Largest picture side in pixels (GPU framebuffers are at most 16384; 8192 keeps a picture below 256 MB).
MAX_PIXELS = 8192


def register(commands) -> None:
    p = command(commands, run_render, extra="viewer")
    add_shape_options(p)
    p.add_argument("--field", action="append", required=True,
                   help="field to draw (repeatable): gisif:G, sfe:J, hks:T, wks:E, labels:K, sfd, agd, mgd, x, y, z")
    p.add_argument("--source", type=integer(0), default=None, help="source vertex: SFD field and orbit marks")
    p.add_argument("--view", choices=list(VIEWS), default="front",
                   help="camera direction in the shape's own frame (default front: its broadest side, e.g. a "
                        "person's front or an animal's flank; side: turned 90 degrees about the up axis; top: from "
                        "above); the whole shape is always in the picture")
    p.add_argument("--up", choices=UPS, default="y",
                   help="the shape's axis that points up in the picture (default y; TOSCA shapes are z-up); "
                        "auto guesses it from the principal axes")
    p.add_argument("--cmap", default=None,
                   help="matplotlib colour map of continuous fields (default viridis; segment labels use tab20); "
                        "orbit marks take the colour farthest from the map's")
    p.add_argument("--colorbar", action=argparse.BooleanOptionalAction, default=True,
                   help="a colour bar under each panel with the field's quantity and its minimum, middle and maximum "
                        "(default on; --no-colorbar leaves it out)")
    p.add_argument("--map", type=Path, default=None, metavar="FILE.npz",
                   help="draw a map of 'gisif mirror' or 'gisif symmetries' (its npz) as a colour transfer: the "
                        "--field (one) beside the same field pulled back through the map, one panel per element")
    p.add_argument("--element", type=integer(0), default=None,
                   help="with --map of 'gisif symmetries': only this element (default every element)")
    titles = p.add_mutually_exclusive_group()
    titles.add_argument("--title", action="append", default=None,
                        help="the title of a panel instead of the field's own (repeatable: one per --field, in order)")
    titles.add_argument("--no-title", action="store_true", help="no titles above the panels")
    p.add_argument("--grid", action="store_true",
                   help="put all --field panels side by side in one figure (implied by several --field)")
    p.add_argument("--width", type=integer(16, MAX_PIXELS), default=800,
                   help="width of each panel in pixels (16 to 8192, default 800)")
    p.add_argument("--height", type=integer(16, MAX_PIXELS), default=800,
                   help="height of each panel in pixels (16 to 8192, default 800)")
    p.add_argument("--out", type=Path, required=True, help="PNG file")

    p = command(commands, run_view, extra="viewer")
    add_shape_options(p)
    p.add_argument("results", type=Path, nargs="?", default=None, help="STEM.npz written by gisif analyze")


def run_render(args) -> None:
    """Headless picture of fields (polyscope EGL).

    Render one or more fields of a shape headlessly (polyscope's EGL backend) to a PNG. FIELD names: gisif:G,
    sfe:J, hks:T, wks:E (T, E index the 100 default scales), labels:K, sfd (with --source), agd, mgd, x, y, z.
    """
    if args.out.suffix.lower() != ".png":
        raise ParameterError(f"--out {args.out}: render writes PNG pictures; name the file .png")
    claim_outputs(args, [args.out])
    from ..fields import check_field_name, named_field, pulled_back
    from ..viewer import render
    from .runner import read_and_analyze

    for name in args.field:
        check_field_name(name)
    if args.map is not None and len(args.field) != 1:
        raise ParameterError(f"--map draws one --field and its transfer through the map; {len(args.field)} given")
    if args.element is not None and args.map is None:
        raise ParameterError("--element picks an element of --map; pass --map FILE.npz")
    if args.map is None and args.title is not None and len(args.title) != len(args.field):
        raise ParameterError(f"{len(args.title)} --title for {len(args.field)} --field; give one title per panel")
    analysis = read_and_analyze(args)
    fields = [named_field(analysis, name, args.source) for name in args.field]
    if args.map is not None:
        fields = fields + [pulled_back(fields[0], T, what) for T, what in chosen_maps(args, analysis.shape.n_vertices)]
    if args.title is not None and len(args.title) != len(fields):
        raise ParameterError(f"{len(args.title)} --title for {len(fields)} panels; give one title per panel")
    if args.title is not None or args.no_title:
        fields = [dataclasses.replace(f, label="" if args.no_title else title)
                  for f, title in zip(fields, args.title or [""] * len(fields))]
    marks = None if args.source is None else analysis.orbit(args.source).ids
    render(analysis.shape, fields, args.out, args.view, (args.width, args.height), args.cmap, args.colorbar, marks,
           args.up)
    say(args, f"wrote {args.out}")
    finish(args, [args.out], fields=[f.label for f in fields])


def chosen_maps(args, n: int) -> list:
    """The maps of ``--map`` (``gisif.app.fields.read_maps``), only ``--element`` where given."""
    from ..fields import read_maps

    maps = read_maps(args.map, n)
    if args.element is None:
        return maps
    if args.element >= len(maps):
        raise ParameterError(f"--element {args.element}: {args.map} holds {len(maps)} map(s), 0..{len(maps) - 1}")
    return [maps[args.element]]


def run_view(args) -> None:
    """Interactive viewer (polyscope window).

    Open SHAPE in polyscope with every GISIF, SFE component, HKS/WKS (sliders), segmentation labels; click a
    vertex for SFD and its orbit (shift-click adds sources); regroup with another eps/m without a new solve.
    RESULTS.npz (from analyze) is reused when given.
    """
    from ...analysis.saved import read_analysis
    from ...shapes.io import read_shape
    from ..viewer import check_display, view
    from .runner import read_and_analyze

    check_display()
    if args.results is not None:
        view(read_analysis(args.results, read_shape(args.shape, as_points=args.as_points)))
    else:
        view(read_and_analyze(args))
    finish(args, [])
