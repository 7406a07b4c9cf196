//! The checked-in C header is what cbindgen generates from the crate today: any change
//! to the C ABI's source without regenerating the header fails here.
//!
//! Regenerate: `DSR_UPDATE_HEADER=1 cargo test -p controller-ffi --test header`.
//!
//! One step after cbindgen: a macro whose value is negative is parenthesised
//! (`#define DSR_E_NULL (-1)`), so that it expands safely in any expression (MISRA C:2012
//! Dir 4.9 / CERT PRE02-C; cbindgen drops the parentheses of the Rust source). Unsigned
//! constants get their `u` suffix from the Rust literals (`1u32 << 3` -> `(1u << 3)`).
//!
//! A second step appends the configuration keys as `DSR_KEY_*` constants, from the
//! controller's key table (`controller::config_keys`, which `dictionary/`'s tests hold to
//! the dictionary): `#define DSR_KEY_MODEL_LINKS_0_MASS 0x0110u`.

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
    let generated = parenthesise_negative_macros(&String::from_utf8(generated).expect("UTF-8"));
    let generated = with_key_constants(&generated);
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

/// `model.links[0].mass` -> `MODEL_LINKS_0_MASS`.
fn c_name(key: &str) -> String {
    let mut s: String = key
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    while s.contains("__") {
        s = s.replace("__", "_");
    }
    s.trim_matches('_').to_owned()
}

/// The header with a `DSR_KEY_*` block before its include guard's `#endif`.
fn with_key_constants(header: &str) -> String {
    let mut block = String::from(
        "// Configuration keys (`dsr_config_set`, `dsr_config_get`; docs/PROTOCOL.md section 14,\n\
         // dictionary/dsr.toml `config_keys`: type, unit, range, default). Since 1.1.\n",
    );
    for (key, name) in controller::config_keys::KEYS
        .iter()
        .zip(controller::config_keys::NAMES)
    {
        block.push_str(&format!(
            "#define DSR_KEY_{} 0x{key:04X}u  // {name}\n",
            c_name(name)
        ));
    }
    block.push('\n');
    let guard = "#endif  /* DSR_CONTROLLER_H */";
    match header.rfind(guard) {
        Some(at) => format!("{}{block}{}", &header[..at], &header[at..]),
        None => format!("{header}{block}"),
    }
}

#[test]
fn key_constant_names_are_unique_c_identifiers() {
    let names: std::collections::BTreeSet<_> = controller::config_keys::NAMES
        .iter()
        .map(|n| c_name(n))
        .collect();
    assert_eq!(names.len(), controller::config_keys::NAMES.len());
    assert_eq!(c_name("model.links[0].mass"), "MODEL_LINKS_0_MASS");
    assert_eq!(c_name("torque_limit[6]"), "TORQUE_LIMIT_6");
}

/// `#define NAME -N` -> `#define NAME (-N)`; every other line unchanged.
fn parenthesise_negative_macros(header: &str) -> String {
    let mut out = String::with_capacity(header.len() + 64);
    for line in header.split_inclusive('\n') {
        let body = line.trim_end_matches('\n');
        let mut words = body.splitn(3, ' ');
        match (words.next(), words.next(), words.next()) {
            (Some("#define"), Some(name), Some(value))
                if value.starts_with('-') && value[1..].bytes().all(|b| b.is_ascii_digit()) =>
            {
                out.push_str(&format!("#define {name} ({value})"));
                out.push_str(&line[body.len()..]);
            }
            _ => out.push_str(line),
        }
    }
    out
}

#[test]
fn negative_macros_are_parenthesised_and_nothing_else_changes() {
    let h = "#define A -12\n#define B 3u\n#define C (1u << 2)\nint f(int x); // -1\n";
    assert_eq!(
        parenthesise_negative_macros(h),
        "#define A (-12)\n#define B 3u\n#define C (1u << 2)\nint f(int x); // -1\n"
    );
}
