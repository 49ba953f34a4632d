//! Reading the text file a signal is made from (a PEER record, a trajectory CSV): the size is
//! capped before anything is read, the content must be UTF-8, and every failure is an
//! [`Error::File`] naming the path.

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// The text of `path` (a leading UTF-8 byte-order mark removed); `what` names the kind of file
/// in the messages. Files larger than `max_bytes` are refused unread.
pub(crate) fn read_text(path: &Path, max_bytes: u64, what: &str) -> Result<String> {
    let fail = |message: String| Error::file(path.display(), message);
    let file = std::fs::File::open(path).map_err(|e| fail(format!("cannot be read: {e}")))?;
    let meta = file.metadata().map_err(|e| fail(format!("cannot be read: {e}")))?;
    if meta.is_dir() {
        return Err(fail(format!("is a directory, expected {what}")));
    }
    if meta.len() > max_bytes {
        return Err(fail(format!("is {} bytes, expected at most {max_bytes} bytes for {what}", meta.len())));
    }
    // `take` also bounds what a special file (a pipe, /dev/zero) can deliver
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max_bytes + 1).read_to_end(&mut bytes).map_err(|e| fail(format!("cannot be read: {e}")))?;
    if bytes.len() as u64 > max_bytes {
        return Err(fail(format!("holds more than {max_bytes} bytes, expected at most that for {what}")));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        let good = &e.as_bytes()[..e.utf8_error().valid_up_to()];
        let line = good.iter().filter(|&&b| b == b'\n').count() + 1;
        let byte = e.as_bytes()[good.len()];
        fail(format!("is not UTF-8 text: byte 0x{byte:02X} on line {line} (offset {}); expected {what} as UTF-8 (or ASCII) text", good.len()))
    })?;
    Ok(match text.strip_prefix('\u{FEFF}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_large_binary_and_missing_files_naming_them() {
        let dir = std::env::temp_dir().join(format!("servohex-text-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.txt");
        std::fs::write(&path, b"\xEF\xBB\xBFok\nline two \xFF\n").unwrap();
        let e = read_text(&path, 100, "a test file").unwrap_err().to_string();
        assert!(e.contains("a.txt") && e.contains("not UTF-8") && e.contains("0xFF on line 2"), "{e}");
        std::fs::write(&path, b"\xEF\xBB\xBFok\n").unwrap();
        assert_eq!(read_text(&path, 100, "a test file").unwrap(), "ok\n");
        let e = read_text(&path, 3, "a test file").unwrap_err().to_string();
        assert!(e.contains("6 bytes") && e.contains("at most 3"), "{e}");
        let e = read_text(&dir, 3, "a test file").unwrap_err().to_string();
        assert!(e.contains("directory"), "{e}");
        let e = read_text(&dir.join("missing"), 3, "a test file").unwrap_err();
        assert!(matches!(e, Error::File { .. }) && e.to_string().contains("cannot be read"), "{e}");
    }
}
