"""Packed 1-bit rows (gems.image.bitpack): numpy.packbits layout, uint32 words, tails, mirrors."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from gems.image import bitpack as bp

RNG = np.random.default_rng(7)
IMG = RNG.random((5, 13, 77)) < 0.4  # width 77: a 5-pixel tail in uint8 words, 13 in uint32 words


def test_pack_matches_numpy_packbits_and_unpack_inverts_it():
    ours = np.asarray(bp.pack_bits(IMG))
    np.testing.assert_array_equal(ours, np.packbits(IMG, axis=-1))
    np.testing.assert_array_equal(np.asarray(bp.unpack_bits(ours, 77)), IMG)
    np.testing.assert_array_equal(np.asarray(bp.unpack_bits(ours)), np.unpackbits(ours, axis=-1).astype(bool))
    # every byte value round-trips (exhaustive)
    allb = np.arange(256, dtype=np.uint8)[:, None]
    np.testing.assert_array_equal(np.asarray(bp.unpack_bits(allb)), np.unpackbits(allb, axis=-1).astype(bool))


def test_uint32_words_are_big_endian_groups_of_four_bytes():
    words = np.asarray(bp.pack_bits(IMG, jnp.uint32))
    assert words.dtype == np.uint32 and words.shape == (5, 13, 3)
    by = np.packbits(IMG, axis=-1)
    by = np.pad(by, [(0, 0), (0, 0), (0, 12 - by.shape[-1])])
    np.testing.assert_array_equal(words, by.view(">u4").astype(np.uint32))
    np.testing.assert_array_equal(np.asarray(bp.unpack_bits(words, 77)), IMG)


def test_tail_padding_is_zero_and_nonzero_values_are_ones():
    words = np.asarray(bp.pack_bits(np.full((1, 77), 3)))  # any nonzero value is a 1
    assert words[0, -1] == 0b11111000  # 5 tail pixels, 3 zero padding bits


@pytest.mark.parametrize("dtype", [jnp.uint8, jnp.uint16, jnp.uint32])
def test_reverse_bits_is_numpy_bitorder_little(dtype):
    b = bp.word_bits(dtype)
    w = jnp.asarray(RNG.integers(0, 2**b, (200,), dtype=np.uint64).astype(np.dtype(dtype)))
    bits = np.asarray(bp.unpack_bits(w[:, None]))
    np.testing.assert_array_equal(np.asarray(bp.unpack_bits(bp.reverse_bits(w)[:, None])), bits[:, ::-1])
    if b == 8:  # the gem's bit_reverse_byte table: unpackbits little-endian, packed big-endian
        allb = np.arange(256, dtype=np.uint8)
        ref = np.packbits(np.unpackbits(allb[:, None], axis=-1, bitorder="little"), axis=-1)[:, 0]
        np.testing.assert_array_equal(np.asarray(bp.reverse_bits(allb)), ref)


@pytest.mark.parametrize("dtype", [jnp.uint8, jnp.uint32])
@pytest.mark.parametrize("width", [64, 77, 33])
def test_mirror_rows_keeps_the_tail(dtype, width):
    img = IMG[..., :width]
    m = bp.mirror_rows(bp.pack_bits(img, dtype), width)
    np.testing.assert_array_equal(np.asarray(bp.unpack_bits(m, width)), img[..., ::-1])
    assert not np.asarray(bp.unpack_bits(m))[..., width:].any()


def test_jit_and_vmap():
    f = jax.jit(lambda x: bp.unpack_bits(bp.pack_bits(x, jnp.uint32), 77))
    np.testing.assert_array_equal(np.asarray(jax.vmap(f)(jnp.asarray(IMG))), IMG)


def test_bad_input():
    with pytest.raises(ValueError, match="uint8, uint16 or uint32"):
        bp.pack_bits(IMG, jnp.int32)
    with pytest.raises(ValueError, match="uint8, uint16 or uint32"):
        bp.unpack_bits(np.zeros((2, 3), np.int64))
    with pytest.raises(ValueError, match="scalar"):
        bp.pack_bits(1)
    with pytest.raises(ValueError, match="width"):
        bp.unpack_bits(np.zeros((2, 3), np.uint8), 25)
    with pytest.raises(ValueError, match="width"):
        bp.mirror_rows(np.zeros((2, 3), np.uint8), 16)
    with pytest.raises(ValueError, match="width"):
        bp.words_per_row(-1)
    assert bp.words_per_row(77) == 10 and bp.words_per_row(77, np.uint32) == 3
