"""biped package."""
