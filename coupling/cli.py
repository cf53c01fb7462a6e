"""The ``wallimpact`` command line."""

from __future__ import annotations

import argparse
import logging
import sys


def _model(args: argparse.Namespace) -> None:
    from coupling.model_sweep import run

    nc, png = run(args.config, args.output)
    logging.getLogger("wallimpact").info("wrote %s and %s", nc, png)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``wallimpact`` with its subcommands."""
    parser = argparse.ArgumentParser(prog="wallimpact", description=__doc__)
    parser.add_argument("-q", "--quiet", action="store_true", help="log warnings and errors only")
    sub = parser.add_subparsers(dest="command", required=True)
    model = sub.add_parser("model", help="evaluate the shock model over a slope sweep fed with a synthetic surge")
    model.add_argument("config", help="TOML config, e.g. campaigns/model_slopes.toml")
    model.add_argument("-o", "--output", default="results/model_slopes", help="output directory")
    model.set_defaults(func=_model)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``wallimpact`` console script."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING if args.quiet else logging.INFO, format="%(name)s: %(message)s")
    try:
        args.func(args)
    except (ValueError, FileNotFoundError) as err:
        print(f"wallimpact {args.command}: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
