"""The one place the version is written: pyproject.toml (scikit-build-core's regex
provider), CMakeLists.txt (project(VERSION)), ``rac --version`` and saved results read it."""

__version__ = "0.2.0"
