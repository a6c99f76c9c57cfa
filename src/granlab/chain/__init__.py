"""The LWD and DCP chains as data: the typed stage model, the shared drop and compaction, each test's
stages, the deck a stage renders, and the explicit registry of stages by name."""
