"""Optional dependencies: one import helper whose error names the extra to install."""

from __future__ import annotations

import importlib

#: The distribution name on PyPI (``import rac`` stays ``rac``; ``rac`` on PyPI is another project).
DIST = "rac-control"

#: extra -> what it brings (pyproject.toml [project.optional-dependencies])
EXTRAS = {
    "study": "pandas and dask[distributed]",
    "mujoco": "the MuJoCo Python bindings",
    "docs": "mkdocs and mkdocstrings",
    "test": "pytest, the C++ build tools and every optional peer",
    "bench": "the pinned benchmark peers",
}


def install_hint(extra: str) -> str:
    """The pip command that installs ``extra``, e.g. ``pip install 'rac-control[study]'``."""
    return f"pip install '{DIST}[{extra}]'"


class MissingDependency(ImportError):
    """An optional dependency is not installed; the message names the extra that brings it."""


def require(module: str, extra: str, what: str):
    """Import ``module`` or raise `MissingDependency` naming ``extra``.

    ``what`` says what needed it, e.g. ``"SimulationResult.to_dataframe()"``.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingDependency(
            f"{what} needs {module.split('.')[0]}, which is not installed: {install_hint(extra)}"
        ) from exc
