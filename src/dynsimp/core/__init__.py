"""Numeric core: DeNOC matrices and the compiled recursions."""
