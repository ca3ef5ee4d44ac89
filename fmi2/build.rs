//! Compiles the C logger used by the tests only (a C-variadic function cannot be defined in
//! stable Rust); it is linked into test targets and nothing else.

fn main() {
    println!("cargo:rerun-if-changed=tests/support/logger.c");
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    cc::Build::new()
        .file("tests/support/logger.c")
        .cargo_metadata(false)
        .compile("fmi2_test_logger");
    println!("cargo:rustc-link-arg-tests={out}/libfmi2_test_logger.a");
}
