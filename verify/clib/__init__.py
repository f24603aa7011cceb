"""clib package."""
