"""Benchmarks (`make bench`) and the generator of docs/results.md (`make results`)."""
