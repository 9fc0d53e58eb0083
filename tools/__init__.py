"""Benchmarks, launchers and map tools; a package so the benchmarks can share measurements."""
