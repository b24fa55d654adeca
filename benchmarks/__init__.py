"""Benchmarks of tbmap: ``make bench`` (``python -m benchmarks [NAME ...]``).

Every module ``benchmarks/bench_NAME.py`` defines ``run(quick: bool) -> None``, which
measures its cases and the baselines they are compared against in the same run and prints
a table of medians and ratios. Timings are never asserted by unit tests.
"""
