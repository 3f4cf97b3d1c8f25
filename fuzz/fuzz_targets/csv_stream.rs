//! The streaming monitor on arbitrary bytes (the ACC example): records or error records,
//! never a panic; a file-level error only for a bad header.
#![no_main]

use boundwatch::design::{design, Gain};
use boundwatch::config::SystemFile;
use boundwatch::runtime::{run_stream, RuntimeConfig};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn acc() -> &'static (SystemFile, Gain) {
    static ACC: OnceLock<(SystemFile, Gain)> = OnceLock::new();
    ACC.get_or_init(|| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/acc.toml");
        let spec = SystemFile::load(&path, None).expect("the example loads");
        let gain = design(&spec.model, &spec.design).expect("the example's design");
        (spec, gain)
    })
}

fuzz_target!(|data: &[u8]| {
    let (spec, gain) = acc();
    let input = std::io::BufReader::with_capacity(64, data);
    let _ = run_stream(RuntimeConfig::from_system_file(spec, gain), input, std::io::sink());
});
