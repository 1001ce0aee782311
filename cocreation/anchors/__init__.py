"""Semantic anchor bank: musical seeds with style, tempo/metre, score image, playability, plan."""
