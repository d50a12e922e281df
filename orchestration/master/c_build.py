"""The master's own C sources compiled on first use: one shared library per version of a
source and its header, in the cache folder, written atomically so that concurrent workers
never load a partial file. The step loop (``loop.c``, :mod:`.native_loop`) and the FMI 3.0
call adapter (``fmi3_calls.c``, :mod:`.fmi3`) are built here."""

from __future__ import annotations

import hashlib
import subprocess
import sysconfig
from pathlib import Path

from orchestration.files import atomic_path
from orchestration.resources import cache_dir

__all__ = ["compile_library"]


def compile_library(source: Path, header: Path, stem: str,
                    dest_dir: Path | None = None) -> Path:
    """``source`` (which includes ``header``) compiled to ``DEST/<stem>-<digest>.so``, the
    digest that of both files, unless that file exists; its path. ``dest_dir`` defaults to
    the cache folder. RuntimeError with the compiler's message when it cannot be built."""
    digest = hashlib.sha256(source.read_bytes() + header.read_bytes()).hexdigest()[:16]
    folder = Path(dest_dir) if dest_dir is not None else cache_dir()
    target = folder / f"{stem}-{digest}.so"
    if target.is_file():
        return target
    folder.mkdir(parents=True, exist_ok=True)
    cc = (sysconfig.get_config_var("CC") or "cc").split()[0]
    with atomic_path(target) as tmp:
        cmd = [cc, "-shared", "-fPIC", "-O2", str(source), "-o", str(tmp)]
        try:
            done = subprocess.run(cmd, capture_output=True, text=True)
        except OSError as exc:
            raise RuntimeError(f"cannot run the C compiler {cc!r}: {exc}") from None
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed: {done.stderr.strip()}")
    return target
