"""``twolink verify``: the model's agreement with independent references, measured now."""

from __future__ import annotations

import argparse
import json

from ..reference.verification import all_agreements


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``verify`` subcommand to ``subparsers``."""
    parser = subparsers.add_parser(
        "verify",
        help="measure the model against the closed form, sympy and finite differences",
        description="Print the worst relative error of each comparison of the Pinocchio model "
        "against an independent reference, over seeded random arms and states. The closed form and the "
        "derivation the sympy reference repeats are in docs/model.md §2.",
    )
    parser.add_argument("--quick", action="store_true", help="fewer random cases")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Measure and print the agreement figures (as JSON with --json); exit status 0."""
    rows = all_agreements(quick=args.quick)
    if args.json:
        print(json.dumps([r.__dict__ for r in rows], indent=2))
        return 0
    width = max(len(r.quantity) for r in rows)
    ref_width = max(len(r.reference) for r in rows)
    print(f"{'quantity':<{width}}  {'reference':<{ref_width}}  {'worst rel. error':>16}  {'cases':>5}")
    print("-" * (width + ref_width + 28))
    for r in rows:
        print(f"{r.quantity:<{width}}  {r.reference:<{ref_width}}  {r.worst_relative_error:>16.2e}  {r.cases:>5}")
    return 0
