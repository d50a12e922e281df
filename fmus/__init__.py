"""The built FMUs, the project's deliverables: package data of the distribution,
imported as ``orchestration._fmus`` (see orchestration/resources.py)."""
