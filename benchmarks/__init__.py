"""Benchmarks: ``python -m benchmarks`` prints a table of median wall times against the issues' floors."""
