"""Replan: a numeric planner for the MMPP (§4.2, §6.6, App. A) and adapters for external planners."""
