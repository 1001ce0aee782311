"""copolicy closed-loop evaluation, co-creation study and reports."""
