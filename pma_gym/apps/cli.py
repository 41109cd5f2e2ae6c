"""Command line: ``pma-gym reproduce | train | benchmark``.

Each subcommand lives in its own module, which exposes ``register(subparsers)`` adding its
parser with ``set_defaults(func=...)``; heavy imports (torch, SB3) happen inside ``func``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

COMMANDS = (
    ("reproduce", "pma_gym.apps.reproduce"),
    ("train", "train.cli"),
    ("benchmark", "pma_gym.apps.benchmark"),
    ("excite", "pma_gym.apps.identify"),
    ("identify", "pma_gym.apps.identify"),
    ("sweep", "train.sweep"),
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


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:  # the output folder, if any, is left as it was (pma_gym.output)
        print(f"pma-gym {args.command}: interrupted; an unfinished output folder is not kept",
              file=sys.stderr)
        return 130
    except (ValueError, ModuleNotFoundError) as exc:  # one line
        print(f"pma-gym {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # FileNotFoundError names the file; others: reason and file
        msg = str(exc) if isinstance(exc, FileNotFoundError) or not exc.strerror else \
            f"{exc.strerror}: {exc.filename!r}" if exc.filename else exc.strerror
        print(f"pma-gym {args.command}: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
