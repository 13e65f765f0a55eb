"""The offline sentence encoder and its cache."""

from __future__ import annotations

import numpy as np
import pytest

from como_core.models.text_encoder import CachedEncoder, ClipTextEncoder, make_text_encoder


class CountingEncoder:
    """The real MiniLM encoder, counting how many texts reach it."""

    def __init__(self, inner):
        self.inner, self.name, self.dim, self.seen = inner, inner.name, inner.dim, 0

    def encode(self, texts):
        self.seen += len(texts)
        return self.inner.encode(texts)


def test_minilm_embeds_offline_and_knows_what_is_similar(minilm):
    vecs = minilm.encode(["a person walks forward", "someone is walking ahead",
                          "a person waves with the left hand"])
    assert vecs.shape == (3, 384) and vecs.dtype == np.float32
    assert np.allclose(np.linalg.norm(vecs, axis=1), 1, atol=1e-5)
    walk_walk, walk_wave = vecs[0] @ vecs[1], vecs[0] @ vecs[2]
    assert walk_walk > walk_wave + 0.2


def test_cache_answers_repeats_from_memory_and_disk(minilm, tmp_path):
    counting = CountingEncoder(minilm)
    cached = CachedEncoder(counting, tmp_path)
    first = cached.encode(["a person kicks", "a person bows", "a person kicks"])
    assert counting.seen == 2
    again = cached.encode(["a person bows"])
    assert counting.seen == 2 and np.array_equal(again[0], first[1])
    cached.save()
    fresh = CachedEncoder(CountingEncoder(minilm), tmp_path)
    assert np.array_equal(fresh.encode(["a person kicks"])[0], first[0])
    assert fresh.encoder.seen == 0


def test_cache_file_is_two_arrays_and_the_first_layout_is_carried_over(minilm, tmp_path):
    texts = ["a person sits", "a person stands"]
    vectors = minilm.encode(texts)
    first = tmp_path / "text-embeddings-minilm-l6-v2.npz"                  # one array per text
    np.savez(first, **{CachedEncoder.key(t): v for t, v in zip(texts, vectors)})
    old = CachedEncoder(CountingEncoder(minilm), tmp_path)
    assert np.array_equal(old.encode(texts), vectors) and old.encoder.seen == 0
    old.save()
    with np.load(old.path) as data:
        assert old.path != first and sorted(data.files) == ["keys", "vectors"]
        assert data["vectors"].shape == (2, 384)
    first.unlink()
    again = CachedEncoder(CountingEncoder(minilm), tmp_path)
    assert np.array_equal(again.encode(texts[::-1]), vectors[::-1]) and again.encoder.seen == 0


def test_damaged_cache_is_rebuilt(minilm, tmp_path):
    cached = CachedEncoder(minilm, tmp_path)
    cached.path.write_bytes(b"not a zip")
    assert cached.encode(["a person runs"]).shape == (1, 384)


def test_clip_needs_local_weights_and_says_so(tmp_path):
    with pytest.raises(FileNotFoundError, match="not a CLIP model folder"):
        ClipTextEncoder(tmp_path)
    with pytest.raises(ValueError, match="unknown text encoder"):
        make_text_encoder("word2vec")
