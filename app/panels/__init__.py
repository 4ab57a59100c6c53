"""Result panels: the exact check, allocation / auto-fix, similarity transfer and delta design."""
