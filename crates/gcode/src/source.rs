//! Splitting program text into physical lines (LF, CR or CRLF ends) and
//! remembering where each line starts, so O-word loops and subroutine calls
//! can jump back without keeping parsed blocks in memory.

use crate::span::FileId;

/// One program or subroutine file held as text.
#[derive(Debug, Clone)]
pub struct Source {
    /// Name shown in diagnostics.
    pub name: String,
    /// The text itself.
    pub text: String,
    /// Which file this is.
    pub id: FileId,
}

/// A cursor over the lines of one source; cheap to copy, so a loop start or a
/// subroutine entry point is just a saved cursor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Cursor {
    /// Byte offset of the next line.
    pub pos: usize,
    /// 1-based number of the next line.
    pub line: u32,
}

impl Cursor {
    /// The start of a file.
    pub const START: Cursor = Cursor { pos: 0, line: 1 };
}

/// One physical line: its text without the line end, its byte offset and number.
#[derive(Debug, Clone, Copy)]
pub struct Line<'a> {
    pub text: &'a str,
    pub start: usize,
    pub number: u32,
}

impl Line<'_> {
    /// The span of the whole line in file `file` (column 1).
    pub fn span(&self, file: usize) -> crate::span::Span {
        crate::span::Span {
            file: file as u16,
            start: self.start,
            len: self.text.len(),
            line: self.number,
            col: 1,
        }
    }
}

/// Reads the line at `cur` and advances it; `None` at end of text.
pub fn next_line<'a>(text: &'a str, cur: &mut Cursor) -> Option<Line<'a>> {
    let bytes = text.as_bytes();
    if cur.pos >= bytes.len() {
        return None;
    }
    let start = cur.pos;
    let rest = &bytes[start..];
    // memchr-like scan for the first CR or LF.
    let end = rest
        .iter()
        .position(|&b| b == b'\n' || b == b'\r')
        .map_or(bytes.len(), |i| start + i);
    let mut next = end;
    if next < bytes.len() {
        next += if bytes[next] == b'\r' && bytes.get(next + 1) == Some(&b'\n') {
            2
        } else {
            1
        };
    }
    let line = Line {
        text: &text[start..end],
        start,
        number: cur.line,
    };
    cur.pos = next;
    cur.line += 1;
    Some(line)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_line_ends() {
        let text = "a\nb\r\nc\rd";
        let mut cur = Cursor::START;
        let mut got = Vec::new();
        while let Some(l) = next_line(text, &mut cur) {
            got.push((l.text, l.number, l.start));
        }
        assert_eq!(
            got,
            vec![("a", 1, 0), ("b", 2, 2), ("c", 3, 5), ("d", 4, 7)]
        );
    }
}
