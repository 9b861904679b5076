"""Planning: SV′ against Euclidean distance, collision and motion checks, their tables."""
