"""Simulated Unimate MK-II 2000 driver node."""
