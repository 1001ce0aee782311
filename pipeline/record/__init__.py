"""Raw recording: one MCAP file per episode, the collect orchestration and its manifest."""
