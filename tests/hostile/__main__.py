"""``python -m tests.hostile [--jobs N] [NAME-PATTERN]``: run the hostile-input corpus and
print its table by failure class, then every case that was not ``clear``."""

from __future__ import annotations

import argparse
import fnmatch
import os
import sys
from concurrent.futures import ThreadPoolExecutor

from tests.hostile import cases  # noqa: F401 -- registers the cases
from tests.hostile.corpus import REGISTRY, run_case, table


def main() -> int:
    """Run the corpus; exit 1 if any case was not clear."""
    parser = argparse.ArgumentParser(prog="python -m tests.hostile", description=__doc__)
    parser.add_argument("pattern", nargs="?", default="*", help="run only cases whose name matches (fnmatch)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="cases run at once")
    args = parser.parse_args()
    names = [n for n in REGISTRY if fnmatch.fnmatch(n, args.pattern)]
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        outcomes = list(pool.map(run_case, names))
    print(table(outcomes))
    bad = [o for o in outcomes if o.outcome != "clear"]
    for o in bad:
        print(f"\n{o.case} [{o.outcome}, {o.seconds:.1f} s]: {o.detail}"
              + (f"; left {o.leftovers}" if o.leftovers else ""))
    print(f"\n{len(outcomes)} cases, {len(outcomes) - len(bad)} clear")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
