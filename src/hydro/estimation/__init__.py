"""Environment estimators (thesis ch. 5.3, 5.4)."""
