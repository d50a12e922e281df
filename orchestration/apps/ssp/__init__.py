"""SSP 1.0 export and import, the generated scenario source FMU, third-party masters.

Modules: :mod:`.model` (neutral system description), :mod:`.fmu_info` (components from
FMU files), :mod:`.writer` / :mod:`.reader` (``.ssp`` files; the reader's parts:
:mod:`.package` (members, lines, places), :mod:`.experiment` (time grid), :mod:`.flatten`
(nested systems, system connectors, connections), :mod:`.values` and :mod:`.mapping`
(parameter values, ParameterMapping)), :mod:`.source_table` and
:mod:`.source_fmu` (the ``EhssSource`` FMUs, pythonfmu and native), :mod:`.export`
(``ehss export-ssp``), :mod:`.run_ssp` (``ehss run FILE.ssp``), :mod:`.third_party` (ecos
CLI, ecospy, fmpy's SSP runner) and :mod:`.chost` (the project's own master in C, for the
native FMUs without Python). See docs/interop.md.
"""

#: Which FMUs ``ehss export-ssp`` packs (:mod:`.export`), the default first: the native C
#: twins and source, or the scenario's own FMUs with the pythonfmu source.
FMU_CHOICES: tuple[str, ...] = ("native", "scenario")
