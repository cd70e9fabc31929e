"""Part II of Graphics Gems III: numerical and programming techniques (chapters to come)."""
