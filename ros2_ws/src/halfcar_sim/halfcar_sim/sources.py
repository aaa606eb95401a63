"""Where the force applied over a step came from (no numeric imports: the runner and the bag tools read it)."""

# Where the force applied over a step came from: the values of PlantTruth.command_source (the
# message's COMMAND_* constants; a test holds the two equal).
COMMAND_FRESH = 0
COMMAND_STALE = 1
COMMAND_FALLBACK = 2
COMMAND_REFUSED = 3
