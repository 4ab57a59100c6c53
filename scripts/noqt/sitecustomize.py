"""Put on PYTHONPATH to make Qt unimportable, proving that ``core`` never needs it."""

import sys
from importlib.abc import MetaPathFinder

BLOCKED = ("PySide6", "shiboken6", "superqt", "pytestqt")


class _BlockQt(MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        if fullname.split(".")[0] in BLOCKED:
            raise ImportError(f"{fullname} is blocked: core must run without Qt")
        return None


sys.meta_path.insert(0, _BlockQt())
