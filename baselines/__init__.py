"""Baselines for the counterweight design problem: the seed's gradient projection on Haines' chart,
SLSQP, random search, Nelder-Mead and Stable-Baselines3 agents; ``python -m baselines.compare``."""
