"""numba's cache for kernels that call into other modules.

numba stamps each cached kernel with its own source file only, so a kernel that calls a compiled function
of another module keeps its cached machine code when only that other module changes: a development
checkout that edits ``compiled_closure.py`` would run the Newton of ``compiled_newton.py`` on the old
closure rows. :func:`tie` ties a group of modules together: once per process, before any of their kernels
runs, it compares a digest of the group's sources with the one recorded beside their cache, and where it
differs (or is not there) deletes the group's cached kernels, so that they compile again. A clean
checkout or an install has nothing stale; this keeps a changed one from serving stale code.
"""

from __future__ import annotations

import hashlib
import os
import types
from pathlib import Path

_TIED: set[str] = set()


def _probe() -> None:
    """A stand-in kernel for numba's cache to place: only its source file matters."""


def cache_dir(py_file: Path) -> Path:
    """Where numba caches the kernels of ``py_file``: beside it (``__pycache__``), or under
    ``NUMBA_CACHE_DIR`` where that is set (numba's own choice for a function of that file).

    Raises:
        OSError: neither (a read-only install: numba then caches under the user's home, where sources that
            do not change cannot leave stale code).
    """
    if not os.environ.get("NUMBA_CACHE_DIR"):
        here = py_file.parent / "__pycache__"
        if os.access(py_file.parent, os.W_OK) and (not here.exists() or os.access(here, os.W_OK)):
            return here
        raise OSError(f"{py_file.parent} is not writable")
    # deferred: numba (importing pmstiff does not load it; this is the NUMBA_CACHE_DIR case only)
    from numba.core.caching import CompileResultCacheImpl

    stand_in = types.FunctionType(_probe.__code__.replace(co_filename=str(py_file)), {}, "_probe")
    return Path(CompileResultCacheImpl(stand_in).locator.get_cache_path())


def tie(group: str, files) -> None:
    """Delete the cached kernels of ``files`` (the source files of one group) once their digest differs
    from the one recorded for ``group``, then record it. Once per process and group; a cache that cannot
    be read or written (a read-only install) is left as it is."""
    if group in _TIED:
        return
    _TIED.add(group)
    files = sorted(Path(f) for f in files)
    try:
        digest = hashlib.sha256(b"".join(f.name.encode() + f.read_bytes() for f in files)).hexdigest()
        dirs = {f: cache_dir(f) for f in files}
        stamp = dirs[files[0]] / f"pmstiff-{group}.kernels"
        if stamp.is_file() and stamp.read_text(encoding="ascii") == digest:
            return
        for f, d in dirs.items():
            for cached in d.glob(f"{f.stem}.*.nb[ic]"):
                cached.unlink(missing_ok=True)
        stamp.parent.mkdir(parents=True, exist_ok=True)
        part = stamp.with_name(f"{stamp.name}.{os.getpid()}")
        part.write_text(digest, encoding="ascii")
        os.replace(part, stamp)
    except Exception:          # no cache here, or a numba whose internals differ: leave the cache as it is
        return
