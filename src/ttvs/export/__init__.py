"""ttvs.export (stage package)."""
