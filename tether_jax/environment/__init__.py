"""Orbital environment: gravity, Earth rotation and frames, atmospheres, Sun, drag."""
