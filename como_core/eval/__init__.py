"""Measuring the trained networks, all in one place.

- ``metrics``: pure functions over joints, grids and embeddings: MPJPE (the one definition),
  code fidelity, FID, R-precision, MM-Dist, Diversity, MModality, confidence intervals.
- ``decoder``: a decoder's reconstruction of a dataset split from its own grids (the trainer's
  validation and ``como eval decoder``).
- ``table``: the paper's Table 1 with our text-motion evaluator (``como eval``).
- ``keywords``: keyword adherence and per-content recognizability (``como eval keywords``).
"""
