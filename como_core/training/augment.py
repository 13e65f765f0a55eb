"""Moved to ``como_core.mirroring`` (keyword states mirror with it outside training); this name
stays for code written against it."""

from ..mirroring import feature_mirror_map, mirror_features, mirror_text  # noqa: F401
