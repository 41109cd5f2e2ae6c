"""The ``pma-gym`` entry point, outside the package: a Ctrl-C while the package is still being
imported (gymnasium, numba, numpy) gives the command's one line too, not a traceback.

It imports nothing of the package before its ``try``, so that no import of the package can escape it.
"""

from __future__ import annotations

import signal
import sys


def is_interrupt(exc: BaseException | None, through: tuple[type, ...] = (BaseException,)) -> bool:
    """Whether a KeyboardInterrupt is ``exc`` or stands in its chain of causes, followed through
    exceptions of the types ``through`` only (an import that Ctrl-C broke may come out as an
    ImportError or SystemError with the interrupt as its cause; a compiled call as a SystemError)."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        if not isinstance(exc, through):
            return False
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def main() -> int:
    # The interrupt is noted by the handler itself: one that lands in an extension module's
    # initialisation can come out as an ImportError with no KeyboardInterrupt in its chain.
    caught: list[bool] = []

    def on_sigint(signum: int, frame: object) -> None:
        caught.append(True)
        raise KeyboardInterrupt

    previous = signal.default_int_handler  # Python's own, unless the handler below replaced it
    try:
        previous = signal.signal(signal.SIGINT, on_sigint)
        from pma_gym.apps.cli import main as run
    except BaseException as exc:
        if not (caught or is_interrupt(exc)):
            raise
        print("pma-gym: interrupted while starting; nothing was written", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGINT, previous)
    return run()


if __name__ == "__main__":
    sys.exit(main())
