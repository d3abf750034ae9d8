"""Mechanical model of the servo-axis (thesis chapter 2): blocks, chain, gearbox-output load."""
