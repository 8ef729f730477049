"""Python benchmarks of rac against NumPy, MuJoCo and Pinocchio: ``rac bench`` without
the CLI. ``python bench/run_python.py --out bench/results/python.json`` (see README.md)."""

import pathlib
import sys

from rac.bench import cli_main

if __name__ == "__main__":
    argv = sys.argv[1:]
    if "--bench-dir" not in argv:
        argv += ["--bench-dir", str(pathlib.Path(__file__).resolve().parent)]
    sys.exit(cli_main(argv))
