"""Numeric code generated from the symbolic derivation (do not edit by hand)."""
