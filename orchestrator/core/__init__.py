"""Shared leaves: the error types and their one-line messages, JSON-safe data, the strict Jinja environment."""
