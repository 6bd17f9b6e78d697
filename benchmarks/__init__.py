"""Benchmarks of the compiled batch simulator (``make bench``)."""
