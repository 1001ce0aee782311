"""copolicy policies and trainer."""
