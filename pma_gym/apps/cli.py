"""Command line: ``pma-gym reproduce | train | benchmark``.

Each subcommand lives in its own module, which exposes ``register(subparsers)`` adding its
parser with ``set_defaults(func=...)``; heavy imports (torch, SB3) happen inside ``func``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from pma_gym_cli import is_interrupt

COMMANDS = (
    ("reproduce", "pma_gym.apps.reproduce"),
    ("train", "train.cli"),
    ("benchmark", "pma_gym.apps.benchmark"),
    ("excite", "pma_gym.apps.identify"),
    ("identify", "pma_gym.apps.identify"),
    ("sweep", "train.sweep"),
    ("antagonist", "pma_gym.apps.antagonist"),
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pma-gym",
        description="Pneumatic muscle actuator simulation: thesis reproduction, RL training, benchmarks.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for _name, module in COMMANDS:
        importlib.import_module(module).register(sub)
    return parser


def interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` is Ctrl-C: a KeyboardInterrupt, or the SystemError a compiled (numba) call
    returns when the interrupt lands inside it ("returned a result with an exception set", the
    KeyboardInterrupt as its cause)."""
    return is_interrupt(exc, through=(SystemError,))


def main(argv: list[str] | None = None) -> int:
    command = "pma-gym"
    try:
        args = build_parser().parse_args(argv)
        command = f"pma-gym {args.command}"
        return int(args.func(args) or 0)
    except (KeyboardInterrupt, SystemError) as exc:  # the output folder, if any, is left as it was
        if not interrupted(exc):
            raise
        print(f"{command}: interrupted; an unfinished output folder is not kept", file=sys.stderr)
        return 130
    except (ValueError, ModuleNotFoundError) as exc:  # one line
        print(f"{command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # FileNotFoundError names the file; others: reason and file
        msg = str(exc) if isinstance(exc, FileNotFoundError) or not exc.strerror else \
            f"{exc.strerror}: {exc.filename!r}" if exc.filename else exc.strerror
        print(f"{command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
