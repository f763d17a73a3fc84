"""Joint position controllers (thesis ch. 4.2)."""
