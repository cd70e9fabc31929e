"""Graphics Gems III, re-derived in JAX."""
