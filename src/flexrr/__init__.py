"""flexrr: robust execution of plans that consume continuous resources."""
