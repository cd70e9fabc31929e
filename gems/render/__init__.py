"""Part VII of Graphics Gems III: rendering (chapters to come)."""
