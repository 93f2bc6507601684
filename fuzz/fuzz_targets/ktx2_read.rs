//! Any bytes as a KTX2 file: an error, or a texture that writes back to bytes reading as the same
//! (plus the `KTXwriter` key the writer adds when a file has none).
#![no_main]

use sketch_formats::Ktx2Texture;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    if let Ok(texture) = Ktx2Texture::from_bytes(data) {
        let bytes = texture.to_bytes().expect("a texture read back writes");
        let again = Ktx2Texture::from_bytes(&bytes).expect("what was written reads");
        let mut expected = texture.clone();
        if let Some(writer) = again.key_values.get("KTXwriter") {
            expected
                .key_values
                .entry("KTXwriter".to_owned())
                .or_insert_with(|| writer.clone());
        }
        assert_eq!(expected, again, "KTX2 round trip changed the texture");
    }
});
