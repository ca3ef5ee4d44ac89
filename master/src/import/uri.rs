//! `file:` URIs for `fmuResourceLocation`.

use std::path::Path;

/// `file:///abs/path` with every byte outside the RFC 3986 unreserved set (and `/`)
/// percent-encoded, as fmpy passes it (no trailing slash).
#[must_use]
pub fn file_uri(path: &Path) -> String {
    let mut out = String::from("file://");
    let bytes = path.as_os_str().as_encoded_bytes();
    if !bytes.starts_with(b"/") {
        out.push('/');
    }
    for &b in bytes {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~' | b'/') {
            out.push(char::from(b));
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::file_uri;
    use std::path::Path;

    #[test]
    fn encodes_reserved_and_non_ascii_bytes() {
        assert_eq!(
            file_uri(Path::new("/tmp/a/resources")),
            "file:///tmp/a/resources"
        );
        assert_eq!(
            file_uri(Path::new("/x y/100%/#?")),
            "file:///x%20y/100%25/%23%3F"
        );
        assert_eq!(file_uri(Path::new("/é")), "file:///%C3%A9");
    }
}
