//! The ONNX importer on arbitrary bytes: a network or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = boundwatch::io::parse_onnx(data, "fuzz.onnx");
});
