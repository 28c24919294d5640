"""Pydantic models at the API edge, one module per resource. SI units and radians."""
