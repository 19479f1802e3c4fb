"""Exact derivatives of headline results with respect to the scene's continuous parameters, by
differentiating through the solves: forward-mode derivatives of the assembled systems, and the
implicit function theorem at every root and fixed point (never finite differences)."""
