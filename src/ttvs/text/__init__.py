"""ttvs.text (stage package)."""
