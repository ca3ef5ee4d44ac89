//! Decoding of `fmuResourceLocation` (RFC 8089 `file:` URIs) into a directory path.

use std::path::PathBuf;

/// The directory named by a `file:` URI: `file:///a%20b/resources`, `file:/a/b/`,
/// `file://localhost/a/b`, with or without a trailing slash. Percent escapes are decoded; any
/// other scheme, a remote host or a malformed escape is an error.
pub fn resource_dir(uri: &str) -> Result<PathBuf, String> {
    let scheme_end = uri
        .find(':')
        .ok_or_else(|| format!("{uri:?} is not a URI"))?;
    if !uri[..scheme_end].eq_ignore_ascii_case("file") {
        return Err(format!("{uri:?} is not a file: URI"));
    }
    let rest = &uri[scheme_end + 1..];
    // Drop a query or fragment; neither names part of a path.
    let rest = rest.split(['?', '#']).next().unwrap_or("");
    let path = if let Some(after) = rest.strip_prefix("//") {
        // An authority follows: empty or localhost.
        let slash = after.find('/').unwrap_or(after.len());
        let host = &after[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!("{uri:?} names the remote host {host:?}"));
        }
        &after[slash..]
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!("{uri:?} does not hold an absolute path"));
    }
    let mut bytes = percent_decode(path).map_err(|e| format!("{uri:?}: {e}"))?;
    while bytes.len() > 1 && bytes.last() == Some(&b'/') {
        bytes.pop();
    }
    Ok(bytes_to_path(bytes))
}

fn percent_decode(s: &str) -> Result<Vec<u8>, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b.get(i + 1..i + 3).ok_or("truncated percent escape")?;
            let hi = (hex[0] as char).to_digit(16);
            let lo = (hex[1] as char).to_digit(16);
            match (hi, lo) {
                (Some(hi), Some(lo)) => out.push((hi * 16 + lo) as u8),
                _ => {
                    return Err(format!(
                        "bad percent escape %{}",
                        String::from_utf8_lossy(hex)
                    ))
                }
            }
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Ok(out)
}

#[cfg(unix)]
fn bytes_to_path(bytes: Vec<u8>) -> PathBuf {
    use std::os::unix::ffi::OsStringExt;
    PathBuf::from(std::ffi::OsString::from_vec(bytes))
}

#[cfg(not(unix))]
fn bytes_to_path(bytes: Vec<u8>) -> PathBuf {
    let s = String::from_utf8_lossy(&bytes).into_owned();
    // `/C:/dir` → `C:/dir`
    let b = s.as_bytes();
    if b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
        return PathBuf::from(&s[1..]);
    }
    PathBuf::from(s)
}
