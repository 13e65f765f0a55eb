"""Networks: the decoder (codes → motion); the generator and text encoders follow."""
