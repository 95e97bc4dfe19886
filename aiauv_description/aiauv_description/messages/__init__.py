"""Message bytes: CDR <-> numpy, unchecked field readers, marker bytes, objects, topics."""
