"""FLEX-RR: supervision of plan execution (Ch. 6), environments, stability and the event log."""
