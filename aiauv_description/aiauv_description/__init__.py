"""aiauv_description."""
