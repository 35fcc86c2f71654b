"""File formats: clouds, grasp JSON, MCAP logs, meshes. Knows formats, not algorithms."""
