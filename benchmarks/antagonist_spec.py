"""The antagonistic joint's reference runs and static figures beside an independent prototype's
(docs/model.md 11.6), printed: the same report as ``pma-gym antagonist`` writes, without the figure.

Run: ``python benchmarks/antagonist_spec.py [--valve physical|thesis] [--no-stiffness]`` (a minute
or two). The runs and their figures are ``pma_gym.antagonist_reference``.
"""

from __future__ import annotations

import argparse

from pma_gym.apps.antagonist import report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--valve", choices=["physical", "thesis"], default="physical",
                        help="the valve of both muscles (default: physical)")
    parser.add_argument("--no-stiffness", action="store_true", help="skip the runs with output (b), S")
    args = parser.parse_args()
    lines, _, _ = report(args.valve, "all", not args.no_stiffness)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
