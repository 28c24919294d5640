"""Migration scripts, oldest first (see their `down_revision`)."""
