"""Shipped Hydra configs (installed as the ``esparkour.conf`` package)."""
