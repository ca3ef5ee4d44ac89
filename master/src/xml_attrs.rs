//! The attribute reader of the event-based SSP reader ([`crate::system`], `.ssd` and `.ssv`): an
//! element's attributes by local name (so any namespace prefix works), unescaped, and the typed
//! reads with their messages. (The modelDescription is read with serde into
//! [`fmi2::model_description`].)

use std::collections::HashMap;

use quick_xml::events::BytesStart;

/// An element's attributes: local name → unescaped value.
pub(crate) type Attrs = HashMap<String, String>;

/// The attributes of `e`.
pub(crate) fn attrs(e: &BytesStart<'_>) -> Result<Attrs, String> {
    let mut out = HashMap::new();
    for a in e.attributes() {
        let a = a.map_err(|err| format!("bad attribute: {err}"))?;
        let key = String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned();
        let value = a
            .unescape_value()
            .map_err(|err| format!("bad attribute value: {err}"))?
            .into_owned();
        out.insert(key, value);
    }
    Ok(out)
}

/// The attribute `key` of the element `what`, which must have it.
pub(crate) fn required<'a>(a: &'a Attrs, key: &str, what: &str) -> Result<&'a str, String> {
    a.get(key)
        .map(String::as_str)
        .ok_or_else(|| format!("{what} has no {key} attribute"))
}

/// A number attribute (surrounding white space allowed); `None` when absent.
pub(crate) fn f64_attr(a: &Attrs, key: &str, what: &str) -> Result<Option<f64>, String> {
    a.get(key)
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("{what}: {key}={s:?} is not a number"))
        })
        .transpose()
}
