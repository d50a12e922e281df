"""Define: what the study runs. The laws, plant sets and experiments, the measurement
chain, the laws' search spaces, one run as data and the plan of every run (see the
package docstring of :mod:`orchestration.apps.study` for the map)."""
