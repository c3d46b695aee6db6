"""Executors: the same jobs run by local processes (:mod:`.local`) or Ray tasks (:mod:`.ray`)."""
