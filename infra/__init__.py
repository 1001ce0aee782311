"""Infrastructure every layer uses, and no domain code: atomic writes (`atomic`), outputs a
command owns and resumes (`outputs`), YAML/params loading into typed configs (`config_loading`),
the Ray cluster (`ray_cluster`), HTTP serving (`serving`) and the ONNX runtime (`onnx_runtime`)."""
