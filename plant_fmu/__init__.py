"""EhssPlant: nonlinear electro-hydraulic cylinder (plain physics + pythonfmu slave + build).

The plain modules (``parameters``, ``physics``, ``sensors``) use the standard library only
and relative imports among themselves, so the same files run as ``plant_fmu.*`` here and as
``ehss_plant_core.*`` inside ``EhssPlant.fmu``. This ``__init__`` must stay import-free.
"""
