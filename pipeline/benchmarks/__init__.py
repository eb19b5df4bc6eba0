"""Benchmarks behind ``python -m pipeline.bench``: env overhead, the gradient step, inference latency.
"""
