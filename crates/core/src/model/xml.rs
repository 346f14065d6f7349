//! A linear, non-recursive pass over the URDF's XML before urdf-rs reads it:
//!
//! * it checks that the document is well formed as far as nesting goes (every element
//!   closed, closing tags matching), reporting the line and column of the first problem;
//! * it bounds the nesting depth ([`MAX_DEPTH`]): a document nested thousands of levels
//!   deep would otherwise overflow the stack of the recursive reader behind urdf-rs and
//!   take time quadratic in its depth;
//! * it blanks out the elements the dynamics never reads — `<visual>`, `<collision>`,
//!   `<material>`, `<transmission>`, `<gazebo>` — so that a problem in them (a `<texture/>`
//!   without a file name, a vendor's extension) cannot make a load fail. Blanking keeps
//!   every newline, so the line numbers of later errors still point into the file.
//!
//! Comments, CDATA sections, processing instructions and the DOCTYPE are passed through
//! untouched (urdf-rs refuses external entities itself).

use crate::error::{Error, Result};

/// The deepest nesting accepted. URDF needs about six levels (`robot > link > visual >
/// geometry > mesh`); extension tags add a few.
pub const MAX_DEPTH: usize = 64;

/// The most elements a description may hold (links, joints and everything inside them,
/// ignored elements included): 2,000,000, some 100,000 links — ten times the largest
/// robot description in use — so that a file cannot exhaust memory in the parser.
pub const MAX_ELEMENTS: usize = 2_000_000;

/// The largest description read from a file (bytes): 256 MiB. A longer file (or a
/// device such as `/dev/zero`) is refused after that many bytes, not read to the end.
pub const MAX_FILE_BYTES: u64 = 256 << 20;

/// `Ok` when `path` is a regular file (after symlinks): a FIFO would block the read
/// forever, and a device (`/dev/zero`, a terminal) is no description.
pub(crate) fn check_regular_file(path: &std::path::Path) -> Result<()> {
    let meta = std::fs::metadata(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    if meta.is_file() {
        return Ok(());
    }
    Err(Error::Io {
        path: path.display().to_string(),
        message: if meta.is_dir() {
            "a directory, not a file".into()
        } else {
            "not a regular file (a FIFO, socket or device)".into()
        },
    })
}

/// Reads a model description file, at most [`MAX_FILE_BYTES`], as UTF-8. Only regular
/// files are read.
pub fn read_bounded(path: &std::path::Path) -> Result<String> {
    use std::io::Read;
    let io = |e: std::io::Error| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    check_regular_file(path)?;
    let f = std::fs::File::open(path).map_err(io)?;
    let mut buf = Vec::new();
    let mut reader = f.take(MAX_FILE_BYTES + 1);
    // Read in pieces, so that a device of NUL bytes (`/dev/zero`) is refused at once.
    let mut chunk = vec![0u8; 1 << 16];
    loop {
        let k = reader.read(&mut chunk).map_err(io)?;
        if k == 0 {
            break;
        }
        if let Some(i) = chunk[..k].iter().position(|&c| c == 0) {
            return Err(Error::Io {
                path: path.display().to_string(),
                message: format!("not a text file (a NUL byte at offset {})", buf.len() + i),
            });
        }
        buf.extend_from_slice(&chunk[..k]);
    }
    if buf.len() as u64 > MAX_FILE_BYTES {
        return Err(Error::Io {
            path: path.display().to_string(),
            message: format!(
                "longer than {} MiB, the largest description read",
                MAX_FILE_BYTES >> 20
            ),
        });
    }
    String::from_utf8(buf).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: format!("not UTF-8 text: {e}"),
    })
}

/// Elements whose content the dynamics does not need.
const IGNORED: [&str; 5] = ["visual", "collision", "material", "transmission", "gazebo"];

/// The text urdf-rs reads: `text` with the ignored elements blanked, after the checks.
pub(crate) fn prepare(text: &str) -> Result<String> {
    let b = text.as_bytes();
    let mut out: Vec<u8> = Vec::with_capacity(b.len());
    // Open elements: (name span, byte offset of '<').
    let mut stack: Vec<(usize, usize, usize)> = Vec::new();
    let mut elements = 0usize;
    // Depth at which an ignored element opened, while inside one.
    let mut ignoring: Option<usize> = None;
    let mut i = 0;
    let mut copied = 0; // bytes of `text` handled up to here
    let mut blank_from: Option<usize> = None;
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        let start = i;
        let rest = &b[i..];
        if rest.starts_with(b"<!--") {
            i = find(b, i + 4, b"-->").ok_or_else(|| at(text, start, "comment not closed"))? + 3;
            continue;
        }
        if rest.starts_with(b"<![CDATA[") {
            i = find(b, i + 9, b"]]>")
                .ok_or_else(|| at(text, start, "CDATA section not closed"))?
                + 3;
            continue;
        }
        if rest.starts_with(b"<?") {
            i = find(b, i + 2, b"?>")
                .ok_or_else(|| at(text, start, "processing instruction not closed"))?
                + 2;
            continue;
        }
        if rest.starts_with(b"<!") {
            i = skip_declaration(b, i).ok_or_else(|| at(text, start, "declaration not closed"))?;
            continue;
        }
        let closing = rest.starts_with(b"</");
        let name_start = i + if closing { 2 } else { 1 };
        let mut j = name_start;
        while j < b.len() && !matches!(b[j], b' ' | b'\t' | b'\r' | b'\n' | b'>' | b'/') {
            j += 1;
        }
        let name = &text[name_start..j];
        if name.is_empty() {
            return Err(at(text, start, "'<' not followed by an element name"));
        }
        // The end of the tag, attribute values skipped.
        let mut k = j;
        let mut quote: Option<u8> = None;
        while k < b.len() {
            match (quote, b[k]) {
                (Some(q), c) if c == q => quote = None,
                (Some(_), _) => {}
                (None, c @ (b'"' | b'\'')) => quote = Some(c),
                (None, b'>') => break,
                (None, b'<') => return Err(at(text, k, &format!("'<' inside the tag <{name}>"))),
                _ => {}
            }
            k += 1;
        }
        if k >= b.len() {
            return Err(at(text, start, &format!("tag <{name}> not closed")));
        }
        let self_closing = !closing && k > j && b[k - 1] == b'/';
        i = k + 1;
        if closing {
            match stack.pop() {
                None => {
                    return Err(at(
                        text,
                        start,
                        &format!("closing tag </{name}> without an opening one"),
                    ))
                }
                Some((s, e, _)) if &text[s..e] != name => {
                    return Err(at(
                        text,
                        start,
                        &format!("closing tag </{name}> does not match <{}>", &text[s..e]),
                    ))
                }
                Some(_) => {}
            }
            if ignoring == Some(stack.len()) {
                ignoring = None;
                if let Some(from) = blank_from.take() {
                    out.extend_from_slice(&b[copied..from]);
                    out.extend(b[from..i].iter().filter(|&&c| c == b'\n'));
                    copied = i;
                }
            }
            continue;
        }
        elements += 1;
        if elements > MAX_ELEMENTS {
            return Err(at(
                text,
                start,
                &format!("more than {MAX_ELEMENTS} elements; no robot description is this large"),
            ));
        }
        let ignored_here = ignoring.is_none() && !stack.is_empty() && IGNORED.contains(&name);
        if self_closing {
            if ignored_here {
                out.extend_from_slice(&b[copied..start]);
                out.extend(b[start..i].iter().filter(|&&c| c == b'\n'));
                copied = i;
            }
            continue;
        }
        stack.push((name_start, j, start));
        if stack.len() > MAX_DEPTH {
            let path: Vec<&str> = stack[..4].iter().map(|&(s, e, _)| &text[s..e]).collect();
            return Err(at(
                text,
                start,
                &format!(
                    "elements nested more than {MAX_DEPTH} deep (<{}> …); URDF needs a handful of levels",
                    path.join("> <")
                ),
            ));
        }
        if ignored_here {
            ignoring = Some(stack.len() - 1);
            blank_from = Some(start);
        }
    }
    if let Some(&(s, e, open)) = stack.last() {
        return Err(at(
            text,
            open,
            &format!("element <{}> is never closed", &text[s..e]),
        ));
    }
    out.extend_from_slice(&b[copied..]);
    // Only whole elements (ASCII-delimited) were removed, so the text is still UTF-8.
    String::from_utf8(out).map_err(|e| Error::UrdfParse {
        message: e.to_string(),
    })
}

/// The offset of `needle` in `b` at or after `from`.
fn find(b: &[u8], from: usize, needle: &[u8]) -> Option<usize> {
    b.get(from..)?
        .windows(needle.len())
        .position(|w| w == needle)
        .map(|p| from + p)
}

/// The end of `<!…>` (a DOCTYPE with its internal subset in brackets).
fn skip_declaration(b: &[u8], from: usize) -> Option<usize> {
    let mut depth = 0usize;
    let mut quote: Option<u8> = None;
    for (k, &c) in b.iter().enumerate().skip(from + 2) {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, b'"' | b'\'') => quote = Some(c),
            (None, b'[') => depth += 1,
            (None, b']') => depth = depth.saturating_sub(1),
            (None, b'>') if depth == 0 => return Some(k + 1),
            _ => {}
        }
    }
    None
}

/// A parse error at byte `offset` of `text`, with its line and column (both from 1).
fn at(text: &str, offset: usize, what: &str) -> Error {
    let before = &text.as_bytes()[..offset.min(text.len())];
    let line = 1 + before.iter().filter(|&&c| c == b'\n').count();
    let line_start = before
        .iter()
        .rposition(|&c| c == b'\n')
        .map_or(0, |p| p + 1);
    let column = 1 + String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count();
    Error::UrdfParse {
        message: format!("line {line}, column {column}: {what}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ignored_elements_are_blanked_keeping_lines() {
        let t = "<robot name=\"r\">\n<link name=\"a\"><visual>\n<geometry/></visual>\n<inertial/></link>\n<material name=\"m\"><texture/></material></robot>";
        let p = prepare(t).unwrap();
        assert!(!p.contains("visual") && !p.contains("texture") && p.contains("<inertial/>"));
        assert_eq!(p.lines().count(), t.lines().count());
    }

    #[test]
    fn depth_and_structure_errors_say_where() {
        let deep = format!("<robot>{}", "<a>".repeat(100_000));
        let e = prepare(&deep).unwrap_err().to_string();
        assert!(
            e.contains("nested more than 64") && e.contains("line 1, column"),
            "{e}"
        );
        let e = prepare("<robot>\n  <link name='x'>\n</robot>")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 3, column 1") && e.contains("</robot> does not match <link>"),
            "{e}"
        );
        let e = prepare("<robot><link name='a>'/>").unwrap_err().to_string();
        assert!(e.contains("<robot> is never closed"), "{e}");
        assert!(prepare("<robot><!-- <a> --><![CDATA[<b>]]><?pi x?></robot>").is_ok());
    }
}
