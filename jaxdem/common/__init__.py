"""Shared plumbing: frozen pytrees, input checks, provenance and atomic netCDF writes."""
