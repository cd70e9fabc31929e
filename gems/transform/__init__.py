"""Part III of Graphics Gems III: modeling and transformations."""
