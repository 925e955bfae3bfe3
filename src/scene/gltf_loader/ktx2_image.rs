//! KTX2 images, as glTF files reference them for data textures: the first mip level of a 2D
//! image in an uncompressed 8-bit format (R, RG, RGB, BGR or RGBA; UNORM or SRGB, the texture's
//! use decides its colour space), stored as it is or Zstandard-supercompressed, becomes RGBA8
//! (one channel as grey, two as red and green, as the `image` crate widens PNGs). Basis
//! Universal images (no Vulkan format: BasisLZ / ETC1S or UASTC, as `KHR_texture_basisu`
//! carries them) have their first level transcoded to RGBA8 by the `basisu` crate (a port of
//! the reference transcoder); HDR Basis formats, other block-compressed and wider formats are
//! refused by name. KTX2 rows are tightly packed, row 0 at the top.

use ktx2::{Format, SupercompressionScheme};

use super::panic_reason;

/// A KTX2 file's first 12 bytes.
pub(crate) const KTX2_MAGIC: [u8; 12] = [0xAB, b'K', b'T', b'X', b' ', b'2', b'0', 0xBB, b'\r', b'\n', 0x1A, b'\n'];

/// Largest side of a KTX2 image decoded: a zstd stream that claims more is refused before any
/// memory is taken for it (16,384² RGBA8 is 1 GiB).
pub(crate) const MAX_KTX2_SIDE: u32 = 16_384;

/// A Zstandard level, or a Basis Universal file, may inflate to at most this many times its
/// size plus `INFLATION_SLACK_BYTES`: a file of a few kilobytes that claims a gigabyte of
/// texels (a decompression bomb, or a corrupt header) is refused before the memory is taken;
/// real textures compress far less (ETC1S, the densest Basis format, stores about 1-2 bits a
/// texel against RGBA8's 32).
pub(crate) const MAX_INFLATION: usize = 64;
/// See `MAX_INFLATION`: any image of up to 2048² RGBA8 texels passes, whatever its file.
pub(crate) const INFLATION_SLACK_BYTES: usize = 16 << 20;

/// A decoded KTX2 image: width, height and RGBA8 texels, rows top to bottom.
pub(crate) struct Ktx2Image {
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

/// Decodes `bytes` (a whole KTX2 file), or says in a phrase why not ("is …"). The `ktx2`
/// crate panics on a few malformed data format descriptors (a texel block dimension of 255,
/// found by the corrupted-file test): a file must give an error, never a panic.
pub(crate) fn decode_ktx2(bytes: &[u8]) -> Result<Ktx2Image, String> {
    std::panic::catch_unwind(|| decode_unguarded(bytes)).unwrap_or_else(|payload| {
        Err(format!("is malformed (the KTX2 reader failed: {})", panic_reason(payload.as_ref())))
    })
}

fn decode_unguarded(bytes: &[u8]) -> Result<Ktx2Image, String> {
    let reader = ktx2::Reader::new(bytes).map_err(|e| format!("is not a valid KTX2 file: {e}"))?;
    let header = reader.header();
    const UNSUPPORTED: &str = "voxgi decodes uncompressed 8-bit KTX2 images only";
    let Some(format) = header.format else {
        // The transcoder inflates a Zstandard level to the size the file claims for it.
        let level = reader.levels().next().ok_or("has no image data")?;
        let (claimed, limit) = (level.uncompressed_byte_length, inflation_limit(level.data.len()));
        if header.supercompression_scheme == Some(SupercompressionScheme::Zstandard) && claimed > limit as u64 {
            let stream = level.data.len();
            return Err(format!("claims {claimed} bytes from a {stream}-byte Zstandard stream, beyond {limit}"));
        }
        return decode_basis(bytes);
    };
    let (channels, bgr) = match format {
        Format::R8_UNORM | Format::R8_SRGB => (1, false),
        Format::R8G8_UNORM | Format::R8G8_SRGB => (2, false),
        Format::R8G8B8_UNORM | Format::R8G8B8_SRGB => (3, false),
        Format::B8G8R8_UNORM | Format::B8G8R8_SRGB => (3, true),
        Format::R8G8B8A8_UNORM | Format::R8G8B8A8_SRGB => (4, false),
        other => return Err(format!("is in {other:?}: {UNSUPPORTED}")),
    };
    if header.pixel_depth > 1 || header.layer_count > 1 || header.face_count != 1 {
        return Err("is a 3D, array or cube texture: glTF textures are 2D".into());
    }
    let (width, height) = (header.pixel_width, header.pixel_height.max(1));
    if width.max(height) > MAX_KTX2_SIDE {
        return Err(format!("is {width}x{height}, beyond the {MAX_KTX2_SIDE} texels a side voxgi decodes"));
    }
    let bytes_needed = width as usize * height as usize * channels;
    let level = reader.levels().next().ok_or("has no image data")?;
    let texels = match header.supercompression_scheme {
        None => level.data.to_vec(),
        Some(SupercompressionScheme::Zstandard) => {
            let limit = inflation_limit(level.data.len());
            if bytes_needed > limit {
                let stream = level.data.len();
                return Err(format!(
                    "needs {bytes_needed} bytes from a {stream}-byte Zstandard stream, beyond {limit}"
                ));
            }
            // The capacity bounds the output: a stream that inflates beyond it is an error.
            let mut texels = Vec::with_capacity(bytes_needed);
            ruzstd::decoding::FrameDecoder::new()
                .decode_all_to_vec(level.data, &mut texels)
                .map_err(|e| format!("has a Zstandard stream that does not decode to {bytes_needed} bytes: {e}"))?;
            texels
        }
        Some(other) => return Err(format!("is supercompressed with {other:?}: voxgi reads Zstandard or none")),
    };
    if texels.len() < bytes_needed {
        let found = texels.len();
        return Err(format!(
            "holds {found} bytes for a {width}x{height} image of {channels} channels ({bytes_needed})"
        ));
    }
    let widen = |texel: &[u8]| -> [u8; 4] {
        match (channels, bgr) {
            (1, _) => [texel[0], texel[0], texel[0], 255],
            (2, _) => [texel[0], texel[1], 0, 255],
            (3, true) => [texel[2], texel[1], texel[0], 255],
            (3, false) => [texel[0], texel[1], texel[2], 255],
            _ => [texel[0], texel[1], texel[2], texel[3]],
        }
    };
    let rgba8 = texels[..bytes_needed].chunks_exact(channels).flat_map(widen).collect();
    Ok(Ktx2Image { width, height, rgba8 })
}

/// The most bytes `compressed` bytes may decode to (see `MAX_INFLATION`).
fn inflation_limit(compressed: usize) -> usize {
    compressed.saturating_mul(MAX_INFLATION).saturating_add(INFLATION_SLACK_BYTES)
}

/// A Basis Universal KTX2 file's first level, transcoded to RGBA8.
fn decode_basis(bytes: &[u8]) -> Result<Ktx2Image, String> {
    use basisu::{DecodeFlags, TargetFormat, Transcoder};
    let transcoder = Transcoder::new(bytes)
        .map_err(|e| format!("is Basis Universal (no Vulkan format) and does not open: {e:?}"))?;
    let source = transcoder.source_format();
    if transcoder.layer_count() > 1 || transcoder.face_count() != 1 {
        return Err("is a Basis Universal array or cube texture: glTF textures are 2D".into());
    }
    if !transcoder.supports(TargetFormat::Rgba32) {
        return Err(format!("is Basis Universal {source:?}, which does not transcode to RGBA8 (an HDR format?)"));
    }
    let (width, height) = transcoder.base_dimensions();
    if width.max(height) > MAX_KTX2_SIDE {
        return Err(format!("is {width}x{height}, beyond the {MAX_KTX2_SIDE} texels a side voxgi decodes"));
    }
    let bytes_needed = width as usize * height as usize * 4;
    let limit = inflation_limit(bytes.len());
    if bytes_needed > limit {
        return Err(format!(
            "claims {bytes_needed} bytes of texels from a {}-byte Basis Universal file, beyond {limit}",
            bytes.len()
        ));
    }
    let rgba8 = transcoder
        .transcode(0, TargetFormat::Rgba32, DecodeFlags::NONE)
        .map_err(|e| format!("is Basis Universal {source:?} and does not transcode: {e:?}"))?;
    if rgba8.len() != bytes_needed {
        return Err(format!("transcoded to {} bytes for a {width}x{height} image", rgba8.len()));
    }
    Ok(Ktx2Image { width, height, rgba8 })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A one-level 2D KTX2 file of `vk_format` with `level` as its data, supercompressed by
    /// `scheme` (0 none, 2 Zstandard): the 80-byte header, the level index, an empty data format
    /// descriptor, no key/value or global data.
    fn ktx2_file(
        vk_format: u32,
        (width, height): (u32, u32),
        scheme: u32,
        level: &[u8],
        uncompressed: usize,
    ) -> Vec<u8> {
        let level_offset = 80 + 24 + 4;
        let words = [vk_format, 1, width, height, 0, 0, 1, 1, scheme];
        let mut file = KTX2_MAGIC.to_vec();
        words.iter().for_each(|w| file.extend(w.to_le_bytes()));
        // dfd offset and length, kvd offset and length, sgd offset and length (u64).
        [104u32, 4, 0, 0].iter().for_each(|w| file.extend(w.to_le_bytes()));
        [0u64, 0].iter().for_each(|w| file.extend(w.to_le_bytes()));
        [level_offset as u64, level.len() as u64, uncompressed as u64]
            .iter()
            .for_each(|w| file.extend(w.to_le_bytes()));
        file.extend(4u32.to_le_bytes());
        file.extend(level);
        file
    }

    /// A one-level 2D UASTC file (Basis Universal, as `KHR_texture_basisu` carries it): the
    /// header, the level index, a data format descriptor of colour model UASTC (166) with one
    /// RGBA sample, and `blocks` (16 bytes each), Zstandard-supercompressed if `zstd`.
    fn uastc_file((width, height): (u32, u32), blocks: &[[u8; 16]], zstd: bool) -> Vec<u8> {
        let raw: Vec<u8> = blocks.iter().flatten().copied().collect();
        let level = if zstd {
            ruzstd::encoding::compress_to_vec(&raw[..], ruzstd::encoding::CompressionLevel::Fastest)
        } else {
            raw.clone()
        };
        const DFD_OFFSET: u32 = 80 + 24;
        const DFD_BYTES: u32 = 44;
        // UASTC levels align to their 16-byte blocks.
        const LEVEL_OFFSET: u64 = 160;
        let words = [0, 1, width, height, 0, 0, 1, 1, if zstd { 2 } else { 0 }];
        let mut file = KTX2_MAGIC.to_vec();
        words.iter().for_each(|w| file.extend(w.to_le_bytes()));
        [DFD_OFFSET, DFD_BYTES, 0, 0].iter().for_each(|w| file.extend(w.to_le_bytes()));
        [0u64, 0, LEVEL_OFFSET, level.len() as u64, raw.len() as u64].iter().for_each(|w| file.extend(w.to_le_bytes()));
        // Total size; the basic block's header (vendor 0, type 0; version 2, 40 bytes); colour
        // model 166, BT.709 primaries, sRGB transfer; 4x4 blocks; 16 bytes a plane; one sample
        // of 128 bits, channel RGBA (3), over the whole range.
        let dfd =
            [DFD_BYTES, 0, 2 | 40 << 16, 166 | 1 << 8 | 2 << 16, 3 | 3 << 8, 16, 0, 127 << 16 | 3 << 24, 0, 0, !0];
        dfd.iter().for_each(|w| file.extend(w.to_le_bytes()));
        file.resize(LEVEL_OFFSET as usize, 0);
        file.extend(level);
        file
    }

    /// A UASTC block of one colour (mode 8: its 5-bit code 0x17, then R, G, B and A, 8 bits
    /// each, least significant first).
    fn solid_uastc_block([r, g, b, a]: [u8; 4]) -> [u8; 16] {
        let bits = 0x17u128 | u128::from(r) << 5 | u128::from(g) << 13 | u128::from(b) << 21 | u128::from(a) << 29;
        bits.to_le_bytes()
    }

    const R8G8B8_UNORM: u32 = 23;
    const B8G8R8_SRGB: u32 = 36;
    const R8G8B8A8_SRGB: u32 = 43;
    const R8_UNORM: u32 = 9;

    #[test]
    fn uncompressed_and_zstandard_texels_decode_to_rgba8() {
        let rgb = [10u8, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120];
        let image = decode_ktx2(&ktx2_file(R8G8B8_UNORM, (2, 2), 0, &rgb, 12)).expect("decodes");
        assert_eq!((image.width, image.height), (2, 2));
        assert_eq!(image.rgba8, [10, 20, 30, 255, 40, 50, 60, 255, 70, 80, 90, 255, 100, 110, 120, 255]);
        let bgr = decode_ktx2(&ktx2_file(B8G8R8_SRGB, (1, 1), 0, &[1, 2, 3], 3)).expect("decodes");
        assert_eq!(bgr.rgba8, [3, 2, 1, 255]);
        let grey = decode_ktx2(&ktx2_file(R8_UNORM, (2, 1), 0, &[7, 9], 2)).expect("decodes");
        assert_eq!(grey.rgba8, [7, 7, 7, 255, 9, 9, 9, 255]);
        let rgba: Vec<u8> = (0..64u8).collect();
        let packed = ruzstd::encoding::compress_to_vec(&rgba[..], ruzstd::encoding::CompressionLevel::Fastest);
        let image = decode_ktx2(&ktx2_file(R8G8B8A8_SRGB, (4, 4), 2, &packed, 64)).expect("decodes");
        assert_eq!(image.rgba8, rgba);
    }

    #[test]
    fn basis_universal_uastc_transcodes_to_rgba8() {
        // Two blocks of one colour each, across a 6x3 image: the right block is cut to 2x3.
        let (left, right) = ([200u8, 30, 40, 255], [10u8, 220, 90, 128]);
        let blocks = [solid_uastc_block(left), solid_uastc_block(right)];
        let expected: Vec<u8> = (0..3).flat_map(|_| (0..6).flat_map(|x| if x < 4 { left } else { right })).collect();
        for zstd in [false, true] {
            let image = decode_ktx2(&uastc_file((6, 3), &blocks, zstd)).expect("transcodes");
            assert_eq!((image.width, image.height), (6, 3));
            assert_eq!(image.rgba8, expected, "zstd {zstd}");
        }
        let message = decode_ktx2(&uastc_file((6, 3), &blocks[..1], false)).err().expect("a block short");
        assert!(message.contains("Basis Universal"), "{message}");
    }

    #[test]
    fn what_needs_a_transcoder_or_lies_about_its_size_is_refused_by_name() {
        let refused = |file: Vec<u8>, needle: &str| {
            let message = decode_ktx2(&file).err().expect("refused");
            assert!(message.contains(needle), "'{message}' should mention '{needle}'");
        };
        refused(ktx2_file(0, (4, 4), 1, &[0; 16], 0), "Basis Universal");
        // A texel block dimension of 255 (the descriptor's fifth word, at byte 120), on which the
        // ktx2 crate panics.
        let mut odd_blocks = uastc_file((4, 4), &[solid_uastc_block([0; 4])], false);
        odd_blocks[120] = 255;
        refused(odd_blocks, "malformed");
        // A tiny UASTC file that claims 16,384² texels: refused before the transcode allocates.
        refused(uastc_file((16_384, 16_384), &[solid_uastc_block([0; 4])], true), "beyond");
        refused(ktx2_file(145, (4, 4), 0, &[0; 16], 16), "BC7");
        refused(ktx2_file(R8G8B8_UNORM, (4, 4), 0, &[0; 12], 12), "holds 12 bytes for a 4x4 image of 3 channels (48)");
        refused(ktx2_file(R8G8B8_UNORM, (2, 2), 2, &[1, 2, 3, 4], 12), "Zstandard stream");
        refused(ktx2_file(R8G8B8_UNORM, (1 << 20, 1), 0, &[0; 3], 3), "beyond the 16384 texels");
        // A stream that inflates past the image is an error, not an allocation.
        let flood = ruzstd::encoding::compress_to_vec(&[0u8; 4096][..], ruzstd::encoding::CompressionLevel::Fastest);
        refused(ktx2_file(R8G8B8_UNORM, (2, 2), 2, &flood, 12), "Zstandard stream");
        refused(KTX2_MAGIC.to_vec(), "not a valid KTX2 file");
        // A tiny stream that claims 16,384² texels is refused before anything is allocated.
        refused(ktx2_file(R8G8B8A8_SRGB, (16_384, 16_384), 2, &flood, 1 << 30), "beyond");
    }

    /// Corrupted files (bytes overwritten, the file cut short) decode or are refused, never
    /// panic: the header's offsets, the sizes, the Zstandard stream and the UASTC blocks all
    /// come from the file.
    #[test]
    fn corrupted_files_are_decoded_or_refused() {
        let rgba: Vec<u8> = (0..=255u8).cycle().take(8 * 8 * 4).collect();
        let packed = ruzstd::encoding::compress_to_vec(&rgba[..], ruzstd::encoding::CompressionLevel::Fastest);
        let block = |i: u8| solid_uastc_block([i, 255 - i, i / 2, 255]);
        let seeds = [
            ktx2_file(R8G8B8A8_SRGB, (8, 8), 2, &packed, rgba.len()),
            ktx2_file(R8G8B8A8_SRGB, (8, 8), 0, &rgba, 256),
            uastc_file((8, 8), &[block(0), block(80), block(160), block(240)], false),
            uastc_file((8, 8), &[block(0), block(80), block(160), block(240)], true),
        ];
        let mut state = 0x6b74_7832u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let (mut decoded, mut refused) = (0, 0);
        for case in 0..4000 {
            let mut file = seeds[case % seeds.len()].clone();
            for _ in 0..1 + next() % 4 {
                let at = (next() % file.len() as u64) as usize;
                file[at] = next() as u8;
            }
            if case % 7 == 0 {
                file.truncate((next() % file.len() as u64) as usize);
            }
            match decode_ktx2(&file) {
                Ok(image) => {
                    assert_eq!(image.rgba8.len(), 4 * image.width as usize * image.height as usize);
                    decoded += 1;
                }
                Err(_) => refused += 1,
            }
        }
        assert!(decoded > 0 && refused > 0, "{decoded} decoded, {refused} refused");
    }
}
