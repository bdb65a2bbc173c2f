"""Plant models: one module per component, pure physics plus a thin ECU wrapper."""
