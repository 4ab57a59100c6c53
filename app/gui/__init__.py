"""The desktop window (PySide6): widgets, Qt models that adapt core objects, workers."""
