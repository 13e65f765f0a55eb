"""Data building and trainers: dataset cache (dataset.py), augmentation, checkpoints, trainers."""
