"""The shipped scenarios, presets/ and sweeps/: package data of the distribution,
imported as ``orchestration._scenarios`` (see orchestration/resources.py)."""
