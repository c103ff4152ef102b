"""ttvs.fap (stage package)."""
