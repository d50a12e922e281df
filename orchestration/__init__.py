"""Co-simulation master, scenarios and the ``ehss`` command line for ehss-cosim."""
