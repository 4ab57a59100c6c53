"""Similarity transfer of tolerances to robots of the same family (serial paper, Problems 1-3)."""
