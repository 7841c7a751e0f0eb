"""Benchmarks run by ``glovelab bench NAME``: each module has ``add_arguments`` and ``run``."""
