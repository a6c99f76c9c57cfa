"""The chain configuration: sections with units, ranges and PFC macro names, presets and stage files,
validated at load time; and the versioned migration of older config.json formats."""
