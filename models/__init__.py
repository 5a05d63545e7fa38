"""hhc.models: rotor physics."""
