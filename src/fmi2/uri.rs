//! `fmuResourceLocation` as real hosts pass it (see fmi-hosts.md): `file:///p`, `file:/p`,
//! `file://localhost/p`, `file:////p`, with or without a trailing slash, percent-encoded.

use std::path::PathBuf;

/// The local directory a resource URI names.
pub fn resource_dir(uri: &str) -> Result<PathBuf, String> {
    let rest = if let Some(rest) = strip_prefix_ignore_case(uri, "file:") {
        rest
    } else if uri.starts_with('/') {
        // Some hand-written hosts pass a plain absolute path.
        uri
    } else {
        return Err(format!("resource location \"{uri}\" is not a file: URI"));
    };
    let path = if let Some(after) = rest.strip_prefix("//") {
        // Authority form: file://host/path. Only an empty host or localhost is local.
        if after.starts_with('/') {
            after
        } else if let Some(p) = strip_prefix_ignore_case(after, "localhost") {
            if !(p.is_empty() || p.starts_with('/')) {
                return Err(format!("resource location \"{uri}\" names a remote host"));
            }
            p
        } else {
            return Err(format!("resource location \"{uri}\" names a remote host"));
        }
    } else {
        rest
    };
    let decoded = percent_decode(path).map_err(|e| format!("resource location \"{uri}\": {e}"))?;
    // Collapse the extra slashes of file:////p.
    let trimmed = decoded.trim_start_matches('/');
    if trimmed.len() == decoded.len() {
        return Err(format!(
            "resource location \"{uri}\" is not an absolute path"
        ));
    }
    let mut path = String::from("/");
    path.push_str(trimmed.trim_end_matches('/'));
    Ok(PathBuf::from(path))
}

fn strip_prefix_ignore_case<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    let head = s.get(..prefix.len())?;
    head.eq_ignore_ascii_case(prefix)
        .then(|| &s[prefix.len()..])
}

fn percent_decode(s: &str) -> Result<String, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape at byte {i}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "percent escapes do not decode to UTF-8".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_hosts_pass() {
        for uri in [
            "file:///tmp/x/resources",
            "file:///tmp/x/resources/",
            "file:/tmp/x/resources",
            "file://localhost/tmp/x/resources",
            "file:////tmp/x/resources",
            "FILE:///tmp/x/resources",
            "/tmp/x/resources",
            "file:///tmp/%78/resources",
        ] {
            assert_eq!(
                resource_dir(uri).unwrap(),
                PathBuf::from("/tmp/x/resources"),
                "{uri}"
            );
        }
        assert_eq!(
            resource_dir("file:///tmp/a%20b/resources").unwrap(),
            PathBuf::from("/tmp/a b/resources")
        );
    }

    #[test]
    fn rejects_what_is_not_local() {
        for uri in [
            "http://x/resources",
            "file://server/share",
            "file:relative/path",
            "file:///bad%zz",
            "file:///bad%4",
            "",
        ] {
            assert!(resource_dir(uri).is_err(), "{uri}");
        }
    }
}
