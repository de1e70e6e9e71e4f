"""A module that fails while it is being imported (for the error-reporting tests)."""

raise RuntimeError("broken_import cannot be imported: its configuration is missing")
