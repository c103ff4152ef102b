"""ttvs.render (stage package)."""
