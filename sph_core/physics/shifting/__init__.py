"""Particle shifting: keeps the particle distribution uniform."""
