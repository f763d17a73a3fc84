"""What every hydro node shares, one concern per module (docs/graph.md, "Every node"); the recorder."""
