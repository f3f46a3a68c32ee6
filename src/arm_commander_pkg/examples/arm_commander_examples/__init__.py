"""Example programs of the GeneralCommander API (see README.md in this folder)."""
