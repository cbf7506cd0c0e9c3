"""Benchmarks of skslice.

A package, so that ``python -m benchmarks.baselines.run`` finds this folder before any
installed distribution shipping a top-level ``benchmarks``.
"""
