"""Benchmarks, run as ``python -m tactile_cli.bench NAME [args]``."""
