"""Qt table models: thin adapters over the immutable core objects of the open project."""
