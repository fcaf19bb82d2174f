"""Shipped pipeline presets (TOML): ``smoke.toml`` (every default; the tiny whole chain),
``quick.toml`` (every analysis stage on the shipped reference study, plus one live run),
``quick-n2000.toml`` (the same stages on the shipped N = 2000 study),
``reference.toml`` (regenerates the reference study), ``reference-n2000.toml`` (the N = 2000
study of the DST region) and ``paper.toml`` (the paper's study)."""
