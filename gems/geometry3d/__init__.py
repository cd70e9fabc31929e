"""Part V of Graphics Gems III: 3-D geometry and algorithms (chapters to come)."""
