"""Where an analysis's files go: ``STEM.npz``, ``STEM.ply`` or ``.vtu``, ``STEM.json`` in the output folder. Nothing
numerical is imported: the command line claims these files before it loads anything.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from ..checks import file_stem
from ..errors import ParameterError, named

#: Mesh formats ``gisif.analysis.saved.write_analysis`` writes the fields in: PLY (MeshLab) and VTU (ParaView).
MESH_FORMATS = ("ply", "vtu")


def output_paths(out_dir: Path, stem: str, formats: tuple[str, ...] = ("ply",)) -> dict[str, Path]:
    """Where ``write_analysis`` puts each file.

    Examples
    --------
    >>> sorted(output_paths(Path("out"), "star", ("ply", "vtu")))
    ['json', 'npz', 'ply', 'vtu']
    """
    unknown = sorted(set(formats) - set(MESH_FORMATS))
    if unknown:
        raise ParameterError(f"{named('formats')} {unknown} are not among "
                             f"{', '.join(MESH_FORMATS)}")
    file_stem(stem, "stem")
    return {ext: Path(out_dir) / f"{stem}.{ext}" for ext in ("npz", *formats, "json")}


def result_files(out_dir: Path, names: Iterable[str], formats: tuple[str, ...] = ("ply",)) -> list[Path]:
    """Every file ``gisif.analysis.saved.write_analysis`` writes for the shapes ``names`` into ``out_dir``: the files
    to claim (``gisif.files.claim``) before the first shape is analyzed.

    Examples
    --------
    >>> [p.name for p in result_files(Path("out"), ["cat.c0", "cat.c1"])]
    ['cat.c0.npz', 'cat.c0.ply', 'cat.c0.json', 'cat.c1.npz', 'cat.c1.ply', 'cat.c1.json']
    """
    return [path for name in names for path in output_paths(out_dir, name, formats).values()]
