"""Controller nodes of the hydro graph."""
