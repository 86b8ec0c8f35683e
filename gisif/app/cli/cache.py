"""``gisif cache info`` and ``gisif cache clear``: the on-disk spectrum cache."""

from __future__ import annotations

from .arguments import command
from .outputs import finish, say


def register(commands) -> None:
    p = command(commands, run_cache, threads=False)
    p.add_argument("action", choices=("info", "clear"), help="info: where, how many entries, size; clear: remove all")


def run_cache(args) -> None:
    """Show or clear the spectrum cache.

    The cache ($GISIF_CACHE_DIR, else ~/.cache/gisif/spectra) keeps computed spectra, verified when read, below
    $GISIF_CACHE_MAX_MB (default 2048) by removing the least recently used entries.
    """
    from ...spectral.cache import SpectrumCache, default_cache_dir, max_cache_bytes

    cache = SpectrumCache(default_cache_dir())
    if args.action == "clear":
        removed = cache.clear()
        say(args, f"removed {removed} entries from {cache.directory}")
        finish(args, [], action="clear", directory=cache.directory, removed=removed)
        return
    entries, size, cap = len(cache.entries()), cache.size(), max_cache_bytes()
    cap_text = "no cap" if cap == float("inf") else f"cap {cap / 2**20:.0f} MiB"
    say(args, f"{cache.directory}: {entries} entries, {size / 2**20:.1f} MiB ({cap_text})"
              f"{'' if cache.owned() or not cache.directory.exists() else '; not a gisif cache folder, so unused'}")
    finish(args, [], action="info", directory=cache.directory, entries=entries, bytes=size,
           cap_bytes=None if cap == float("inf") else int(cap), gisif_cache=cache.owned())
