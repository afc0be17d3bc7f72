"""Symbolic derivation and code generation for pumptrack (not installed with the package)."""
