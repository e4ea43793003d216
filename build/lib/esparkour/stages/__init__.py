"""One module per CLI stage, each exposing ``run(cfg)``."""
