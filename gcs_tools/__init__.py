"""Ground-station tools: the `autogyro` command and what it drives."""
