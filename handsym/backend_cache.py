"""The compiled backend's cache folder: where it is, one lock per key, pruning of old entries.

See :mod:`handsym.backend` (its docstring describes the cache as a whole).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import time
from collections.abc import Callable
from pathlib import Path

__all__ = ["KEEP_PER_MODULE", "PRUNE_AFTER_DAYS", "cache_dir", "key_lock", "load_or_build",
           "prune"]

#: Pruning (after each compile): keep a module's most recently used entries, delete the others
#: once unused for this long (another virtualenv sharing the cache may still use them).
KEEP_PER_MODULE = 3
PRUNE_AFTER_DAYS = 30


def cache_dir() -> Path:
    """Where compiled libraries are kept (see :mod:`handsym.backend`)."""
    env = os.environ.get("HANDSYM_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "handsym"


class key_lock:
    """An exclusive ``flock`` on ``.<module>-<key>.lock`` in the cache folder (blocking); none
    where the lock file cannot be created (a read-only cache)."""

    def __init__(self, directory: Path, module: str, key: str):
        self.path = directory / f".{module}-{key}.lock"

    def __enter__(self):
        try:
            self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError:  # a read-only cache: nobody compiles into it, loading needs no lock
            self._fd = None
            return self
        fcntl.flock(self._fd, fcntl.LOCK_EX)
        return self

    def __exit__(self, *exc):
        if self._fd is not None:
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)


def prune(directory: Path, module: str, keep: str, now: float | None = None) -> list[str]:
    """Delete ``module``'s cache entries other than ``keep`` that are beyond the
    ``KEEP_PER_MODULE`` most recently used and unused for ``PRUNE_AFTER_DAYS`` days, and build
    folders left by crashed compiles (older than a day). Returns the names deleted. (The
    empty lock files stay: deleting one could let two processes each hold "the" lock.)"""
    now = time.time() if now is None else now
    entries = []
    for meta in directory.glob(f"{module}-*.json"):
        key = meta.stem[len(module) + 1:]
        if key != keep:
            try:
                entries.append((meta.stat().st_mtime, key))
            except FileNotFoundError:  # pruned by another process meanwhile
                pass
    entries.sort(reverse=True)
    deleted = []
    for mtime, key in entries[KEEP_PER_MODULE - 1:]:
        if now - mtime < PRUNE_AFTER_DAYS * 86400:
            continue
        with key_lock(directory, module, key):  # not while another process loads it
            for ext in (".json", ".so"):  # metadata first: a reader never sees a lone .json
                (directory / f"{module}-{key}{ext}").unlink(missing_ok=True)
        deleted.append(f"{module}-{key}")
    for build in directory.glob(f".build-{module}-*"):
        try:
            if now - build.stat().st_mtime > 86400:
                shutil.rmtree(build, ignore_errors=True)
                deleted.append(build.name)
        except FileNotFoundError:
            pass
    return deleted


#: What opening a cached library may raise when it is damaged (its loader's errors too).
LOAD_ERRORS = (OSError, ValueError, KeyError, AttributeError, RuntimeError)


def load_or_build(directory: Path, module: str, key: str, build: Callable[[], None],
                  open_: Callable[[Path, dict], object],
                  progress: Callable[[str], object] | None = None):
    """The one way a compiled library ``<module>-<key>`` is taken from the cache: under the
    key's lock, ``build()`` (writes the ``.so`` and then its ``.json`` with ``so_bytes``) when
    the entry is missing; ``open_(so_path, metadata)`` when the library has the size written.
    An entry that does not open (damaged, truncated) is built once more (``progress`` says
    so); a fresh build that does not open raises. After a build the module's old entries are
    pruned; an entry used is touched (what pruning goes by; a read-only cache stays usable).
    Raises what ``build`` raises and :data:`LOAD_ERRORS`."""
    so, meta = directory / f"{module}-{key}.so", directory / f"{module}-{key}.json"
    directory.mkdir(parents=True, exist_ok=True)
    with key_lock(directory, module, key):  # other processes: one builds
        built = False
        for attempt in (0, 1):
            if attempt or not (so.exists() and meta.exists()):
                build()
                built = True
            try:
                info = json.loads(meta.read_text())
                # a truncated library would not fail to load but crash the process (SIGBUS)
                if so.stat().st_size != info["so_bytes"]:
                    raise ValueError(f"{so.name} has {so.stat().st_size} bytes, "
                                     f"{info['so_bytes']} were written (truncated or replaced)")
                out = open_(so, info)
                break
            except LOAD_ERRORS as exc:
                if built:
                    raise
                if progress is not None:
                    progress(f"handsym: the cached '{module}' library does not load ({exc}); "
                             "compiling it again")
    if built:
        prune(directory, module, keep=key)
    else:
        with contextlib.suppress(OSError):
            os.utime(meta)
    return out
