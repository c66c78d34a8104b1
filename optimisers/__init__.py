"""Refiners, one module each, behind ``framework.planning.refiner.Refiner``."""
