"""ttvs.face (stage package)."""
