"""CoMo core: the method, stateless. Formats, skeletons, features, codebook and parser."""

__version__ = "0.1.0"
