"""ttvs.speech (stage package)."""
