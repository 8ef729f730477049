"""``python -m rac``: ``--cmake-dir`` / ``--include-dir`` print install locations;
anything else is the ``rac`` command line."""

from __future__ import annotations

import sys

from ._paths import cmake_dir, include_dir


def _main() -> int:
    if sys.argv[1:] == ["--cmake-dir"]:
        print(cmake_dir())
        return 0
    if sys.argv[1:] == ["--include-dir"]:
        print(include_dir())
        return 0
    from .cli import main

    return main()


if __name__ == "__main__":
    sys.exit(_main())
