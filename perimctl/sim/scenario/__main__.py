"""``python -m perimctl.sim.scenario --readme-table``: print the scenario guide's key table."""

from __future__ import annotations

import argparse
import sys

from .keys import readme_table


def main(argv: list[str] | None = None) -> int:
    """Print the key table (markdown) rendered from the schema; return the exit status."""
    parser = argparse.ArgumentParser(
        prog="python -m perimctl.sim.scenario",
        description="Scenario-file tools.",
    )
    parser.add_argument(
        "--readme-table",
        action="store_true",
        help="print the scenario guide's key table (docs/guide/scenarios.md), from the schema",
    )
    args = parser.parse_args(argv)
    if not args.readme_table:
        parser.print_help()
        return 2
    sys.stdout.write(readme_table() + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
