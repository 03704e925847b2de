"""Benchmarks: one script per pipeline stage (``bench_*.py``); ``python -m bench`` runs them all."""
