"""Environment estimation nodes of the hydro graph."""
