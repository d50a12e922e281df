"""The project's own co-simulation master in C (``ehss_host.c``), for the native FMUs on
Linux and Windows without Python; :mod:`.host` builds it, writes its system file from an
SSP package and runs it (docs/hosts.md)."""
