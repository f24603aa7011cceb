"""wip package."""
