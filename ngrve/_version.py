"""ngrve's version: one home, read by the package, its history files and pyproject.toml."""

__version__ = "0.1.0"
