"""Controllers and the rotor allocation of drake_hri (thesis chapters 2 to 6)."""
