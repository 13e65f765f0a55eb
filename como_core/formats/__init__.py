"""Motion file formats. ``load_motion`` / ``save_motion`` pick the reader or writer by extension."""
