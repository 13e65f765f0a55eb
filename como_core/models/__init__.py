"""Networks: the decoder (codes → motion), the generator (text + keywords → codes), the text
encoders, the text-motion evaluator, and their checkpoints (checkpoint.py)."""
