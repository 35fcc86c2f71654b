"""Object meshes and the bundled cloud corpus."""
