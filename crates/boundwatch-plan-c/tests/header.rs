//! The committed C header is what cbindgen generates from the crate (BW_UPDATE_HEADER=1
//! rewrites it).

use std::path::Path;

#[test]
fn the_committed_header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut generated);
    let path = dir.join("include/bw_plan.h");
    if std::env::var_os("BW_UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("write the header");
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/bw_plan.h is not what cbindgen generates: run `BW_UPDATE_HEADER=1 cargo test -p boundwatch-plan-c --test header` and commit it"
    );
}
