"""Figures: stress–strain curves, micro-crack maps, size-effect and failure-mechanism maps."""
