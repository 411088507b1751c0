"""Files on disk: strict YAML reading, cell files, crash-safe writes."""
