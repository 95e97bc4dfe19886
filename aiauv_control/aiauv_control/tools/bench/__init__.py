"""Benchmarks: the one-process loop, the pipeline and the live view, their table."""
