"""aiauv_control."""
