"""Part VI of Graphics Gems III: ray tracing and radiosity (chapters to come)."""
