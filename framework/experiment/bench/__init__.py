"""Benchmarks: ``tripod bench`` (``report``) and the cost of certification (``certified``)."""
