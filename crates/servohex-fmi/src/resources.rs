//! The FMU's `resources/` folder as `fmi2Instantiate` finds it: the `fmuResourceLocation` URI
//! turned into a path, the config and the description read from it.

use crate::description::{Description, CONFIG_FILE, FILE, MAX_BYTES};
use servohex::{Config, Error, Result};
use std::io::Read;
use std::path::PathBuf;

/// The folder a `file:` URI names ("file:///tmp/x/resources", "file://localhost/…",
/// "file:/…"), with %-escapes decoded; a plain path is taken as it is.
pub fn folder(location: &str) -> Result<PathBuf> {
    let path = match location.strip_prefix("file:") {
        Some(rest) => {
            let rest = rest.strip_prefix("//localhost").or_else(|| rest.strip_prefix("//")).unwrap_or(rest);
            let decoded = percent_decode(rest).ok_or_else(|| Error::Argument(format!("fmuResourceLocation = \"{location}\": a malformed %-escape")))?;
            // file:///C:/x on Windows names C:/x
            match decoded.as_bytes() {
                [b'/', drive, b':', ..] if cfg!(windows) && drive.is_ascii_alphabetic() => decoded[1..].to_string(),
                _ => decoded,
            }
        }
        None if location.contains("://") => {
            return Err(Error::Argument(format!("fmuResourceLocation = \"{location}\": expected a file: URI (the FMU's extracted resources folder)")))
        }
        None => location.to_string(),
    };
    if path.is_empty() {
        return Err(Error::Argument("fmuResourceLocation is empty: expected a file: URI of the FMU's resources folder".into()));
    }
    Ok(PathBuf::from(path))
}

fn percent_decode(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut k = 0;
    while k < bytes.len() {
        if bytes[k] == b'%' {
            let hex = std::str::from_utf8(bytes.get(k + 1..k + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            k += 3;
        } else {
            out.push(bytes[k]);
            k += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The config and the description in `folder`.
pub fn read(folder: &std::path::Path) -> Result<(Config, Description)> {
    let config = Config::from_file(folder.join(CONFIG_FILE))?;
    let path = folder.join(FILE);
    let shown = path.display().to_string();
    let mut bytes = Vec::new();
    std::fs::File::open(&path).and_then(|f| f.take(MAX_BYTES as u64 + 1).read_to_end(&mut bytes)).map_err(|e| {
        Error::file(
            &shown,
            if e.kind() == std::io::ErrorKind::NotFound { "no such file: not the resources folder of a servohex FMU".into() } else { e.to_string() },
        )
    })?;
    if bytes.len() > MAX_BYTES {
        return Err(Error::file(&shown, format!("larger than {MAX_BYTES} bytes: not an FMU description")));
    }
    let text = String::from_utf8(bytes).map_err(|_| Error::file(&shown, "not UTF-8 text"))?;
    Ok((config, Description::from_toml(&text, &shown)?))
}
