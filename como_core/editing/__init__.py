"""Editing code grids: operations, plans, the offline interpreter and the LLM protocol."""
