"""Measurements that print tables, run from the checkout root: ``python -m benchmarks.TOPIC.NAME``.

benchmarks/README.md lists every script, what it measures and which document cites it.
"""
