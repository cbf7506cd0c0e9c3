Not measured yet: run ``benchmarks/bench_sim2real.py``.
