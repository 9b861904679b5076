"""The swept-volume embedding: its accuracy and query cost, large roadmaps over it."""
