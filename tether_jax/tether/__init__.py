"""Massive-tether deployment: N beads on inextensible threads."""
