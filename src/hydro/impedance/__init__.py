"""Position-based impedance control (thesis ch. 4.1, 4.3)."""
