"""Placeholder (to be written by another contributor)."""
