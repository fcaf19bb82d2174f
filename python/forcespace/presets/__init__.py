"""Shipped pipeline presets (TOML): ``smoke.toml`` (every default; the tiny whole chain),
``quick.toml`` (every analysis stage on the shipped reference study, plus one live run),
``reference.toml`` (regenerates the reference study) and ``paper.toml`` (the paper's study)."""
