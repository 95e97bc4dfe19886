"""aiauv_allocation."""
