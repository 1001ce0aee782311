"""ONNX Runtime sessions as this project runs them (no torch import)."""

from __future__ import annotations

from pathlib import Path


def cpu_session(path: Path | str, threads: int = 1):
    """An ONNX Runtime CPU session for the model file `path`, with `threads` intra-op threads."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads, options.inter_op_num_threads = threads, 1
    return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])
