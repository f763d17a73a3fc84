"""Force-reference modifiers producing the position reference X_r (thesis ch. 5)."""
