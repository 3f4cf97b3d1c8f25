//! The NNet, JSON-network and system-file parsers on arbitrary text: a value or an error,
//! never a panic.
#![no_main]

use boundwatch::io::{parse_json_network, parse_nnet};
use boundwatch::config::SystemFile;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = parse_nnet(text, "fuzz.nnet");
    let _ = parse_json_network(text, "fuzz.json");
    let _ =
        SystemFile::from_toml_str(text, std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples").as_path());
});
