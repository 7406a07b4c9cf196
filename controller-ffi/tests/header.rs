//! The checked-in C header is what cbindgen generates from the crate today: any change
//! to the C ABI's source without regenerating the header fails here.
//!
//! Regenerate: `DSR_UPDATE_HEADER=1 cargo test -p controller-ffi --test header`.

#![allow(clippy::expect_used)]

use std::path::PathBuf;

#[test]
fn checked_in_header_matches_cbindgen() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(&dir)
        .with_config(config)
        .generate()
        .expect("cbindgen parses the crate")
        .write(&mut generated);
    let generated = String::from_utf8(generated).expect("header is UTF-8");
    let path = dir.join("include/dsr_controller.h");
    if std::env::var_os("DSR_UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("write header");
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "{} differs from what cbindgen generates from src/lib.rs; regenerate with \
         `DSR_UPDATE_HEADER=1 cargo test -p controller-ffi --test header` and commit it",
        path.display()
    );
}
