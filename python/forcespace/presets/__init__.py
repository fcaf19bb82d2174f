"""Shipped pipeline presets (TOML): ``quick.toml`` (the defaults) and ``paper.toml``."""
