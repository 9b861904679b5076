"""Labeling: time per swept-volume label, convergence as Δ shrinks, throughput on Dask."""
