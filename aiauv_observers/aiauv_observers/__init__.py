"""aiauv_observers."""
