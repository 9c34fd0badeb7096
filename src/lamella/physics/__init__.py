"""Physical terms of the film model, one module per term."""
