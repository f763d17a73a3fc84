"""The simulated Unimate MK-II 2000 (thesis ch. 3)."""
