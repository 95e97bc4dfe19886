"""aiauv_sim."""
