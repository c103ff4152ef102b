"""ttvs.web (stage package)."""
