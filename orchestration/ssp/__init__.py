"""SSP 1.0 export and import, the generated scenario source FMU, third-party masters.

Modules: :mod:`~orchestration.ssp.model` (neutral system description),
:mod:`~orchestration.ssp.fmu_info` (components from FMU files),
:mod:`~orchestration.ssp.writer` / :mod:`~orchestration.ssp.reader` (``.ssp`` files),
:mod:`~orchestration.ssp.source_table` and :mod:`~orchestration.ssp.source_fmu` (the
``EhssSource`` FMU), :mod:`~orchestration.ssp.export` (``ehss export-ssp``),
:mod:`~orchestration.ssp.run_ssp` (``ehss run FILE.ssp``),
:mod:`~orchestration.ssp.third_party` (ecos CLI, ecospy, fmpy's SSP runner) and
:mod:`~orchestration.ssp.reference_case` (the scenario the interop tests run).
See docs/interop.md.
"""
