"""Many agents among spreading hazards (SPEC section 11): safe intervals, prioritized, CBS."""
