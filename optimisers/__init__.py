"""Refiners, one module each, behind ``optimisers.base.Refiner``."""
