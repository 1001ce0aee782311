"""Pitch names, tuned instruments and note plans."""
