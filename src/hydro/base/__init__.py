"""The foundation every layer and every node imports: the sample clock, step timing, validation rules.

Nothing here imports another part of hydro (docs/architecture.md: the layers and their import order).
"""
