"""hhc: higher-harmonic control toolbox."""
