"""Frozen reference implementations, used only as test oracles and benchmark baselines."""
