"""Studies: the paper's figures, claims and manoeuvres; the supplier comparison; the demo."""
