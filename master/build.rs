//! Compiles the C shim that turns the FMU's printf-style logger calls into formatted strings.

fn main() {
    println!("cargo:rerun-if-changed=src/logger_shim.c");
    cc::Build::new()
        .file("src/logger_shim.c")
        .warnings(true)
        .compile("uris_logger_shim");
}
