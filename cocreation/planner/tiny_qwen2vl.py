"""A tiny randomly initialised Qwen2-VL checkpoint with a word-level tokenizer and Qwen2-VL's
image processor, written to disk, so the transformers planner backend runs its real loading,
image-input and generation path offline (tests, benchmarks, smoke runs). It is not a planner:
its output is random and exercises the fallback."""

from pathlib import Path

VISION_TOKENS = ("<|vision_start|>", "<|vision_end|>", "<|image_pad|>", "<|video_pad|>")


def make_tiny_qwen2vl(path: Path) -> Path:
    """Write the tiny checkpoint (config, random weights, tokenizer, image processor) into `path` and return it."""
    import torch
    from tokenizers import Tokenizer, models, pre_tokenizers
    from transformers import (
        Qwen2TokenizerFast,
        Qwen2VLConfig,
        Qwen2VLForConditionalGeneration,
        Qwen2VLImageProcessor,
        Qwen2VLProcessor,
        Qwen2VLVideoProcessor,
    )

    words = [
        "<unk>",
        "<pad>",
        "<eos>",
        *VISION_TOKENS,
        "{",
        "}",
        ":",
        ",",
        '"',
        "intent",
        "create",
        "style",
        "joyful",
        "tempo_bpm",
        "120",
        "json",
    ]
    vocab = {w: i for i, w in enumerate(words + [f"w{i}" for i in range(64 - len(words))])}
    core = Tokenizer(models.WordLevel(vocab, unk_token="<unk>"))
    core.pre_tokenizer = pre_tokenizers.Whitespace()
    tokenizer = Qwen2TokenizerFast(
        tokenizer_object=core, unk_token="<unk>", pad_token="<pad>", eos_token="<eos>", additional_special_tokens=list(VISION_TOKENS)
    )
    config = Qwen2VLConfig(
        text_config={
            "vocab_size": 64,
            "hidden_size": 64,
            "intermediate_size": 128,
            "num_hidden_layers": 2,
            "num_attention_heads": 4,
            "num_key_value_heads": 2,
            "max_position_embeddings": 4096,
            "rope_scaling": {"type": "mrope", "mrope_section": [2, 3, 3]},
            "eos_token_id": 2,
            "pad_token_id": 1,
        },
        vision_config={
            "depth": 1,
            "embed_dim": 32,
            "hidden_size": 64,
            "num_heads": 2,
            "mlp_ratio": 2.0,
            "in_channels": 3,
            "patch_size": 14,
            "spatial_merge_size": 2,
            "temporal_patch_size": 2,
        },
        eos_token_id=2,
        pad_token_id=1,
        vision_start_token_id=vocab["<|vision_start|>"],
        vision_end_token_id=vocab["<|vision_end|>"],
        image_token_id=vocab["<|image_pad|>"],
        video_token_id=vocab["<|video_pad|>"],
    )
    torch.manual_seed(0)
    model = Qwen2VLForConditionalGeneration(config)
    model.save_pretrained(path)
    image_processor = Qwen2VLImageProcessor(min_pixels=56 * 56, max_pixels=112 * 112)  # a 128 x 128 frame -> 8 x 8 patches, 16 image tokens
    Qwen2VLProcessor(image_processor=image_processor, tokenizer=tokenizer, video_processor=Qwen2VLVideoProcessor()).save_pretrained(path)
    return path
