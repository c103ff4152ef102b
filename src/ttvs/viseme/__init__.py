"""ttvs.viseme (stage package)."""
