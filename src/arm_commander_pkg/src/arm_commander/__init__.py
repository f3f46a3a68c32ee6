"""General commander, planning library and robot driver of the workspace."""
