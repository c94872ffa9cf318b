"""Benchmarks: throughput of the thesis scenes and engine blocks (``jaxdem bench``), and the
YADE peer run side by side."""
