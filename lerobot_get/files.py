"""Writing artifacts safely (a failure never leaves half a file, and files get normal permissions, and one
writer at a time), and naming a file by its content."""

from __future__ import annotations

import contextlib
import hashlib
import os
import tempfile
from pathlib import Path

from lerobot_get.errors import LerobotGetError


def umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: Path, data: str | bytes) -> None:
    """Write via a temp file in the same folder and rename it into place."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}-", dir=path.parent)
    except OSError as e:  # name the file the user asked for, not the temp file
        raise OSError(e.errno, e.strerror, str(path)) from None
    try:
        with os.fdopen(fd, "wb" if isinstance(data, bytes) else "w") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~umask())  # mkstemp makes 0600
        os.replace(tmp, path)
    except OSError as e:
        Path(tmp).unlink(missing_ok=True)
        raise OSError(e.errno, e.strerror, str(path)) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def folder_sha256(root: Path, metadata: tuple[str, ...] = ("meta",), listed: tuple[str, ...] = ("data",)) -> str:
    """A folder's identity: the bytes of every file under ``metadata`` and the path and size of every file
    under ``listed`` (a dataset's parquet data is named by its metadata, and hashing gigabytes is slow)."""
    digest = hashlib.sha256()
    for sub, full in [(s, True) for s in metadata] + [(s, False) for s in listed]:
        for path in sorted(p for p in (root / sub).rglob("*") if p.is_file()):
            digest.update(f"{path.relative_to(root)}\0{path.stat().st_size}\0".encode())
            if full:
                digest.update(path.read_bytes())
    return digest.hexdigest()


def file_sha256(path: Path) -> str:
    """Hex SHA-256 of a file's bytes: which weights a dataset or a kept score was made with."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@contextlib.contextmanager
def writer_lock(out: str | Path):
    """Hold the lock of output ``out`` (a folder being made or added to) while inside; a second writer is
    refused at once.

    The lock is ``filelock``'s (an OS lock on the hidden ``.<name>.lock`` beside ``out``): the OS drops it
    when the holder ends however it ends (SIGKILL too), so no stale lock ever needs deleting by hand.
    """
    import filelock

    out = Path(out)
    path = out.parent / f".{out.name}.lock"
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        lock = filelock.FileLock(path, timeout=0)
        lock.acquire()
    except filelock.Timeout:
        raise LerobotGetError(f"{out} is being written by another process (it holds {path}): "
                              "wait for it to finish, or choose another --out") from None
    try:
        yield
    finally:
        lock.release()
