"""Part I of Graphics Gems III: image processing (chapters to come)."""
