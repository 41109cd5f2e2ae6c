"""Output folders of the commands: written whole or not at all, by one writer at a time.

``atomic_output_dir(path, marker, owned)`` yields a hidden sibling folder to write into and
renames it into place when the block ends normally, so an interrupted or failed run leaves the
previous complete folder (or none) instead of a mix of old and new files; files in the folder that
the command does not write (a hand-written README beside a report) are carried over. A lock file
``<path>.lock`` (``fcntl.flock``) makes a second writer to the same folder fail at once. Every
problem with the folder itself (a file in its place, a parent that is a file, no write
permission, a folder that was not written by this command) is a ``ValueError`` with one line
naming the path.
"""

from __future__ import annotations

import contextlib
import errno
import fnmatch
import os
import shutil
import signal
from collections.abc import Iterator
from pathlib import Path
from typing import Any

try:
    import fcntl
except ImportError:  # not POSIX: no lock, the rest still holds
    fcntl = None  # type: ignore[assignment]


def plural(n: int, word: str) -> str:
    """``1 run``, ``2 runs``."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _oserror(path: Path, exc: OSError) -> ValueError:
    return ValueError(f"cannot write the output folder {str(path)!r}: {exc.strerror or exc}")


def check_output_dir(path: str | Path, marker: str) -> Path:
    """``path`` (made absolute) as a folder this command may (re)write, else a ``ValueError``.

    It may be absent, empty, or a previous output of the same command (it holds ``marker``);
    anything else would be deleted by the rename, so it is refused.
    """
    given = str(path)
    path = Path(os.path.abspath(path))
    if not path.name:
        raise ValueError(f"--out {given!r} is the file system root; name a folder")
    for parent in reversed(path.parents):
        if parent.exists() and not parent.is_dir():
            raise ValueError(f"--out {given!r}: {str(parent)!r} is a file, not a folder")
    if path.exists() and not path.is_dir():
        raise ValueError(f"--out {given!r} is a file, not a folder")
    try:
        foreign = path.is_dir() and any(path.iterdir()) and not (path / marker).exists()
    except OSError as exc:
        raise _oserror(path, exc) from None
    if foreign:
        raise ValueError(f"--out {given!r} is a folder with other files (no {marker}): it is replaced "
                         "as a whole, so choose an empty or new folder")
    return path


def _lock(lock_path: Path, path: Path):
    """Open and exclusively lock ``lock_path``; a ``ValueError`` if another process holds it."""
    while True:
        try:
            fh = open(lock_path, "a+")
        except OSError as exc:
            raise _oserror(path, exc) from None
        if fcntl is None:
            return fh
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            fh.close()
            if exc.errno in (errno.EAGAIN, errno.EACCES):
                raise ValueError(f"{str(path)!r} is being written by another process (lock "
                                 f"{str(lock_path)!r}); wait for it or choose another --out") from None
            raise _oserror(path, exc) from None
        try:  # the holder before us may have removed the file after we opened it: lock the new one
            if os.fstat(fh.fileno()).st_ino == os.stat(lock_path).st_ino:
                return fh
        except FileNotFoundError:
            pass
        fh.close()


def _swap(path: Path, tmp: Path, old: Path, owned: tuple[str, ...]) -> None:
    """Move the entries of ``path`` that the command does not own into ``tmp``, then put ``tmp`` in
    the place of ``path``; on an OS error everything goes back and the error is one line."""
    kept: list[str] = []
    try:
        if path.exists():
            for entry in sorted(path.iterdir()):
                if not any(fnmatch.fnmatchcase(entry.name, pat) for pat in owned) \
                        and not (tmp / entry.name).exists():
                    os.rename(entry, tmp / entry.name)
                    kept.append(entry.name)
            os.rename(path, old)
        os.rename(tmp, path)
    except OSError as exc:
        if path.is_dir():
            for name in kept:
                with contextlib.suppress(OSError):
                    os.rename(tmp / name, path / name)
        shutil.rmtree(tmp, ignore_errors=True)
        raise _oserror(path, exc) from None


@contextlib.contextmanager
def atomic_output_dir(path: str | Path, marker: str, owned: tuple[str, ...] = ()) -> Iterator[Path]:
    """Yield a temporary sibling folder of ``path``; on normal exit it takes the place of ``path``.

    ``marker`` is a file every complete output of the command holds (``report.md``,
    ``benchmark.md``, ``config.yml``): an existing non-empty folder without it is refused rather
    than replaced. ``owned``: glob patterns of the other names the command writes. Of an existing
    folder, what matches ``marker`` or ``owned`` is replaced as a whole (a stale figure of an
    earlier run goes with it); anything else (a hand-written README) is carried over unchanged.
    On any exception, ``KeyboardInterrupt`` included, the temporary folder is removed and ``path``
    is left as it was.
    """
    path = check_output_dir(path, marker)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _oserror(path, exc) from None
    lock_path = path.with_name(path.name + ".lock")
    fh = _lock(lock_path, path)
    tmp = path.with_name(f".{path.name}.partial-{os.getpid()}")
    old = path.with_name(f".{path.name}.old-{os.getpid()}")
    try:
        for stale in [*path.parent.glob(f".{path.name}.partial-*"), *path.parent.glob(f".{path.name}.old-*")]:
            shutil.rmtree(stale, ignore_errors=True)  # left by a killed run (we hold the lock)
        try:
            tmp.mkdir()
        except OSError as exc:
            raise _oserror(path, exc) from None
        try:
            yield tmp
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        blocked = _block_sigint()
        try:  # not interrupted by Ctrl-C: path is the old or the new folder
            _swap(path, tmp, old, (marker, *owned))
        finally:
            _restore_sigint(blocked)
        shutil.rmtree(old, ignore_errors=True)
    finally:
        with contextlib.suppress(OSError):
            lock_path.unlink()
        fh.close()


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def worker_pool(jobs: int) -> Iterator[Any]:
    """A ``ProcessPoolExecutor`` whose workers leave Ctrl-C to the parent (no traceback per worker)
    and whose queued tasks are dropped when the parent stops early."""
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=jobs, initializer=_ignore_sigint)
    try:
        yield pool
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _block_sigint() -> bool:
    if not hasattr(signal, "pthread_sigmask"):
        return False
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    return True


def _restore_sigint(blocked: bool) -> None:
    if blocked:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
