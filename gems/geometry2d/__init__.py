"""Part IV of Graphics Gems III: 2-D geometry and algorithms (chapters to come)."""
