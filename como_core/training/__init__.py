"""Building the dataset cache (dataset.py, sources.py, texts.py) and training the networks: one
loop (fit.py) and a task per network (train_decoder.py, train_generator.py, train_evaluator.py),
augmentation (body_augment.py, compose.py), torchrun (distributed.py), packaging (package.py).
Inference never imports this package."""
