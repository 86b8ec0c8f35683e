"""``gisif cache info`` and ``gisif cache clear``: the on-disk spectrum cache."""

from __future__ import annotations

from ...spectral.cache import SpectrumCache, default_cache_dir, max_cache_bytes
from .options import command


def register(commands) -> None:
    p = command(commands, run_cache)
    p.add_argument("action", choices=("info", "clear"), help="info: where, how many entries, size; clear: remove all")


def run_cache(args) -> None:
    """Show or clear the spectrum cache.

    The cache ($GISIF_CACHE_DIR, else ~/.cache/gisif/spectra) keeps computed spectra, verified when read, below
    $GISIF_CACHE_MAX_MB (default 2048) by removing the least recently used entries.
    """
    cache = SpectrumCache(default_cache_dir())
    if args.action == "clear":
        print(f"removed {cache.clear()} entries from {cache.directory}")
        return
    print(f"{cache.directory}: {len(cache.entries())} entries, {cache.size() / 2**20:.1f} MiB "
          f"(cap {max_cache_bytes() / 2**20:.0f} MiB)")
