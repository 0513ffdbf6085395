"""Configuration flatness after Rathinam & Murray (1998)."""
