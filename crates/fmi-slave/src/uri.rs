//! `fmuResourceLocation` as real hosts pass it (see fmi-hosts.md): `file:///p`, `file:/p`,
//! `file://localhost/p`, `file:////p`, with or without a trailing slash, percent-encoded.
//! On Windows the path may start with a drive letter (`file:///C:/Users/x/resources`, as
//! fmpy and Dymola pass it, or a plain `C:\Users\x\resources`).

use std::path::PathBuf;

/// The local directory a resource URI names.
pub fn resource_dir(uri: &str) -> Result<PathBuf, String> {
    resource_path(uri, cfg!(windows)).map(PathBuf::from)
}

/// [`resource_dir`] as text; `windows` accepts drive letters (on Linux `/C:/x` is just a
/// directory called `C:`), so both platforms' rules are tested on either.
fn resource_path(uri: &str, windows: bool) -> Result<String, String> {
    let rest = if let Some(rest) = strip_prefix_ignore_case(uri, "file:") {
        rest
    } else if uri.starts_with('/') || (windows && starts_with_drive(uri)) {
        // Some hand-written hosts pass a plain absolute path.
        uri
    } else {
        return Err(format!("resource location \"{uri}\" is not a file: URI"));
    };
    let path = if let Some(after) = rest.strip_prefix("//") {
        // Authority form: file://host/path. Only an empty host or localhost is local
        // (and, on Windows, a drive letter where the host should be: file://C:/x).
        if after.starts_with('/') || (windows && starts_with_drive(after)) {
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
    if windows && starts_with_drive(trimmed) {
        let dir = trimmed.trim_end_matches(['/', '\\']);
        // `C:` alone would be the current directory of drive C, not its root.
        return Ok(if dir.len() == 2 {
            format!("{dir}/")
        } else {
            dir.to_string()
        });
    }
    if trimmed.len() == decoded.len() {
        return Err(format!(
            "resource location \"{uri}\" is not an absolute path"
        ));
    }
    let mut path = String::from("/");
    path.push_str(trimmed.trim_end_matches('/'));
    Ok(path)
}

/// `C:` followed by a separator or nothing: an absolute path on a Windows drive.
fn starts_with_drive(s: &str) -> bool {
    let b = s.as_bytes();
    b.len() >= 2
        && b[0].is_ascii_alphabetic()
        && b[1] == b':'
        && (b.len() == 2 || b[2] == b'/' || b[2] == b'\\')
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
            for windows in [false, true] {
                assert_eq!(
                    resource_path(uri, windows).unwrap(),
                    "/tmp/x/resources",
                    "{uri}"
                );
            }
        }
        assert_eq!(
            resource_dir("file:///tmp/a%20b/resources").unwrap(),
            PathBuf::from("/tmp/a b/resources")
        );
    }

    #[test]
    fn windows_drive_letters() {
        for (uri, dir) in [
            ("file:///C:/Users/x/resources", "C:/Users/x/resources"),
            ("file:///C:/Users/x/resources/", "C:/Users/x/resources"),
            ("file:/c:/Users/x/resources", "c:/Users/x/resources"),
            (
                "file://localhost/C:/Users/x/resources",
                "C:/Users/x/resources",
            ),
            ("file:////C:/Users/x/resources", "C:/Users/x/resources"),
            ("file://C:/Users/x/resources", "C:/Users/x/resources"),
            ("file:///Z:/tmp/a%20b/resources", "Z:/tmp/a b/resources"),
            ("C:\\Users\\x\\resources\\", "C:\\Users\\x\\resources"),
            ("file:///D:/", "D:/"),
        ] {
            assert_eq!(resource_path(uri, true).unwrap(), dir, "{uri}");
        }
        // On Linux a drive letter is an ordinary directory name, and a bare one is relative.
        assert_eq!(
            resource_path("file:///C:/x/resources", false).unwrap(),
            "/C:/x/resources"
        );
        for uri in ["C:\\x\\resources", "file://C:/x"] {
            assert!(resource_path(uri, false).is_err(), "{uri}");
        }
        // A drive letter needs a separator after the colon: C:x is relative to C's cwd.
        assert!(resource_path("C:x", true).is_err());
        assert!(resource_path("file://server/share", true).is_err());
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
            for windows in [false, true] {
                assert!(resource_path(uri, windows).is_err(), "{uri}");
            }
        }
    }
}
