"""Graph plumbing: bag recorder, graph start-up and supervision."""
