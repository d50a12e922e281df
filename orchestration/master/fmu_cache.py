"""Extracted FMUs kept on disk by content, so each FMU file is unzipped once per machine.

A :class:`~orchestration.master.execution.Runner` loads each FMU from a folder holding
what loading needs (:func:`~orchestration.master.fmi.extract_for_loading`: the model
description, this platform's binaries, ``resources/``). Making that folder and removing
it again costs more than initialising and running the paper scenario on the native pair
(file-system metadata work, slow on a busy disk), so the folder is kept in a cache shared
by every process of the user:

- **Where:** ``$EHSS_FMU_CACHE`` if set to a folder, else ``fmus/`` in
  :func:`~orchestration.resources.cache_dir` (``$XDG_CACHE_HOME/ehss-cosim``, default
  ``~/.cache/ehss-cosim``). ``EHSS_FMU_CACHE=off`` turns the cache off: each runner then
  extracts into a temporary folder of its own and removes it when it closes.
  :func:`clear` (or removing the folder) empties it; at most :data:`MAX_ENTRIES` entries
  are kept, the oldest made go first.
- **Keyed by content:** an entry is named by the SHA-256 of the FMU file, this platform
  and :data:`LAYOUT`, never by path or modification time: a changed FMU is a new entry,
  and the archive is hashed from the same bytes it is extracted from.
- **Created atomically:** extracted into a hidden temporary folder beside the entries,
  with a manifest (each file's size and SHA-256), then renamed into place. Two processes
  that create the same entry at once both extract; the first rename wins and the other
  uses the winner's entry (renaming onto an existing folder fails on POSIX).
- **Checked on every use:** the size and SHA-256 of every file the manifest lists (some
  hundred KiB for the project's FMUs). An entry that fails (a file changed, truncated or
  missing, no manifest) is renamed aside, removed and extracted again. Files an FMU adds
  to its folder (Python's ``__pycache__`` in a pythonfmu FMU's ``resources/``) are not
  part of the check.
- **One live instance per entry and process:** FMUs may keep global state in their
  shared library, and a library loaded twice from one path is loaded once. So while an
  entry is leased (:func:`lease`) in this process, another runner of the same FMU gets
  None and extracts a private copy, as without the cache.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import shutil
import tempfile
import threading
import uuid
from dataclasses import dataclass
from pathlib import Path

from orchestration.resources import cache_dir

#: The environment variable that moves the cache (a folder) or turns it off (``off``).
CACHE_VARIABLE = "EHSS_FMU_CACHE"
#: The version of an entry's layout and of what it holds (part of every entry's name).
LAYOUT = "v1"
#: Entries kept at most; making one more removes the oldest made.
MAX_ENTRIES = 64
MANIFEST = "manifest.json"

_LOCK = threading.Lock()
#: The entries leased in this process (their paths).
_LEASED: set[str] = set()


def cache_root() -> Path | None:
    """The cache's folder, or None if ``EHSS_FMU_CACHE`` turns it off."""
    setting = os.environ.get(CACHE_VARIABLE, "").strip()
    if setting.lower() in ("off", "0", "no", "false"):
        return None
    return Path(setting) if setting else cache_dir() / "fmus"


def entry_path(sha256: str) -> Path | None:
    """The entry of the FMU whose file has the SHA-256 ``sha256`` (None: cache off)."""
    from fmpy import platform

    root = cache_root()
    return None if root is None else root / f"{sha256}-{platform}-{LAYOUT}"


@dataclass
class Lease:
    """An entry leased to one runner: ``folder`` is the extracted FMU to load from;
    :meth:`release` it after the last instance loaded from it is freed."""

    entry: Path
    folder: str

    def release(self) -> None:
        """Let the next runner of this process use the entry."""
        with _LOCK:
            _LEASED.discard(str(self.entry))


def lease(path: str | os.PathLike[str], sha256: str) -> Lease | None:
    """The cached extraction of the FMU ``path`` (SHA-256 ``sha256``), made if needed,
    leased to the caller; None if the cache is off, the entry is leased in this process
    already, ``path`` no longer has that digest, or the cache cannot be written (the
    caller then extracts a private copy)."""
    entry = entry_path(sha256)
    if entry is None:
        return None
    with _LOCK:
        if str(entry) in _LEASED:
            return None
        _LEASED.add(str(entry))
    try:
        folder = _checked(entry) or _create(Path(path), sha256, entry)
    except OSError:
        folder = None
    if folder is None:
        with _LOCK:
            _LEASED.discard(str(entry))
        return None
    return Lease(entry, folder)


def clear() -> int:
    """Remove every entry not leased in this process; returns how many were removed."""
    root = cache_root()
    if root is None or not root.is_dir():
        return 0
    removed = 0
    for entry in root.iterdir():
        with _LOCK:
            if str(entry) in _LEASED:
                continue
        _discard(entry)
        removed += 1
    return removed


def _digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _checked(entry: Path) -> str | None:
    """The entry's FMU folder if every file of its manifest is as it was made; an entry
    that is there but fails is removed (None)."""
    try:
        manifest = json.loads((entry / MANIFEST).read_text())
        folder = entry / "fmu"
        for name, (size, digest) in manifest["files"].items():
            file = folder / name
            if file.stat().st_size != size or _digest(file.read_bytes()) != digest:
                raise ValueError(f"{name} changed")
    except FileNotFoundError:
        if entry.exists():
            _discard(entry)
        return None
    except (OSError, ValueError, KeyError, TypeError):
        _discard(entry)
        return None
    return str(folder)


def _create(path: Path, sha256: str, entry: Path) -> str | None:
    """Extract ``path`` into a new entry (atomically); None if the file is not the one of
    digest ``sha256`` any more."""
    from orchestration.master.fmi import extract_for_loading

    data = path.read_bytes()
    if _digest(data) != sha256:
        return None
    root = entry.parent
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{entry.name}.", suffix=".tmp", dir=root))
    try:
        folder = Path(extract_for_loading(io.BytesIO(data), tmp / "fmu"))
        files = {str(f.relative_to(folder)): (f.stat().st_size, _digest(f.read_bytes()))
                 for f in sorted(folder.rglob("*")) if f.is_file()}
        (tmp / MANIFEST).write_text(json.dumps({"fmu_sha256": sha256, "files": files},
                                               indent=1) + "\n")
        try:
            os.rename(tmp, entry)
        except OSError:  # made by another process meanwhile: use that one
            shutil.rmtree(tmp, ignore_errors=True)
            return _checked(entry)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _prune(root, entry)
    return str(entry / "fmu")


def _prune(root: Path, keep: Path) -> None:
    """Remove the oldest made entries beyond :data:`MAX_ENTRIES` (never ``keep`` nor an
    entry leased in this process); left-over temporaries of killed processes older than
    an hour go too."""
    try:
        entries = [e for e in root.iterdir() if not e.name.startswith(".")]
        stale = [e for e in root.iterdir() if e.name.startswith(".") and e.name.endswith(
            ".tmp") and _age(e) > 3600.0]
    except OSError:
        return
    for tmp in stale:
        shutil.rmtree(tmp, ignore_errors=True)
    if len(entries) <= MAX_ENTRIES:
        return
    entries.sort(key=lambda e: -_age(e))
    with _LOCK:
        leased = set(_LEASED)
    for entry in entries[:len(entries) - MAX_ENTRIES]:
        if entry != keep and str(entry) not in leased:
            _discard(entry)


def _age(path: Path) -> float:
    """Seconds since ``path`` was made (modified), 0 if it is gone."""
    import time

    try:
        return time.time() - path.stat().st_mtime
    except OSError:
        return 0.0


def _discard(entry: Path) -> None:
    """Remove an entry: renamed aside first (one atomic step, so no process sees it half
    removed), then deleted."""
    aside = entry.with_name(f".{entry.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.gone.tmp")
    try:
        os.rename(entry, aside)
    except OSError:
        return  # gone already (another process removed it)
    shutil.rmtree(aside, ignore_errors=True)
