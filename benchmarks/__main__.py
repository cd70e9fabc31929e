"""``python -m benchmarks [tiny|full] [name ...]``: run the benchmarks and print one table."""

from __future__ import annotations

import importlib
import pkgutil
import sys

import benchmarks
from benchmarks._harness import SIZES, table


def modules(names=()):
    found = sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__) if m.name.startswith("bench_"))
    return [importlib.import_module(f"benchmarks.{n}") for n in found if not names or n in names or n[6:] in names]


def main(argv: list[str]) -> int:
    size = argv[0] if argv and argv[0] in SIZES else "full"
    names = [a for a in argv if a not in SIZES]
    rows = []
    for mod in modules(names):
        rows += mod.run(size)
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
