"""Polygon front-tracking solver with a cut-cell bulk solve (see its own issue)."""
