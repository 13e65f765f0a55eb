"""Front ends over the engine: the `como` CLI now, the `como-studio` GUI later."""
