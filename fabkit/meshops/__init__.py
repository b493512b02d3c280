"""Mesh operations that several stages share."""
