"""The CGRAS underwater-imaging application."""
