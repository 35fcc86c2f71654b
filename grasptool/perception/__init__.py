"""Perception: pre-processing (segment), geometric features, the virtual depth camera (scan)."""
