//! Reading one line into a [`Block`]: LinuxCNC's `read_line`/`read_items`.
//!
//! A line is first *cleaned* (whitespace removed and letters lowercased outside
//! comments, comments taken out), then its words are read left to right with
//! every value evaluated at once against the current parameters, because RS274
//! evaluates a line's expressions before any of its assignments take effect.
//! Owns: the word syntax, comments, O-word syntax. Expressions: `expr.rs`.
//! Does not know what a word means (that is `interp`).

mod expr;
mod number;

use crate::block::{Block, OKind, OWord, Target, g_group, letter_index, m_group};
use crate::error::{ErrorKind, GcodeError, Result};
use crate::params::Params;
use crate::span::Span;

/// Line reader with reusable buffers.
#[derive(Debug, Default)]
pub struct Reader {
    /// Cleaned line: lowercase, no whitespace, no comments.
    buf: Vec<u8>,
    /// Where bytes were removed: (index in `buf`, bytes removed before it in
    /// total). Maps a `buf` index back to a source column without keeping
    /// one entry per byte.
    gaps: Vec<(u32, u32)>,
    /// Last comment found while cleaning: byte range in the line, is-semicolon.
    comment: Option<(usize, usize, bool)>,
}

/// Cursor over the cleaned line, with the data needed to evaluate values.
pub(crate) struct Cur<'a> {
    pub b: &'a [u8],
    pub gaps: &'a [(u32, u32)],
    pub i: usize,
    pub params: &'a Params,
    pub line: Span,
    /// Nesting depth of values being read (brackets, `#`, signs, functions).
    pub depth: u32,
}

impl Cur<'_> {
    #[inline]
    pub fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    #[inline]
    pub fn peek_at(&self, k: usize) -> Option<u8> {
        self.b.get(self.i + k).copied()
    }

    /// Span of the byte at the cursor (or the end of the line).
    pub fn span_here(&self) -> Span {
        let col = if self.i >= self.b.len() {
            self.line.len as u32 + 1
        } else {
            let i = self.i as u32;
            let skipped = self
                .gaps
                .iter()
                .rev()
                .find(|(at, _)| *at <= i)
                .map_or(0, |g| g.1);
            i + skipped + 1
        };
        Span {
            start: self.line.start + col as usize - 1,
            len: 1,
            col,
            ..self.line
        }
    }

    pub fn err(&self, kind: ErrorKind) -> GcodeError {
        GcodeError::new(kind, self.span_here())
    }

    /// Whether the cleaned text at the cursor starts with `word`.
    #[inline]
    pub fn at(&self, word: &[u8]) -> bool {
        self.b[self.i..].starts_with(word)
    }
}

/// What a line turned out to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineKind {
    /// An ordinary block (possibly empty).
    Block,
    /// A line holding only `%`.
    Percent,
    /// A block-deleted line (`/` first).
    Deleted,
}

impl Reader {
    /// Cleans `text` (one line), filling `buf`, `gaps` and `comment`.
    fn clean(&mut self, text: &str, line: Span) -> Result<()> {
        self.buf.clear();
        self.gaps.clear();
        self.comment = None;
        let bytes = text.as_bytes();
        let mut i = 0;
        let mut skipped = 0u32;
        let mut gap = false;
        while i < bytes.len() {
            let c = bytes[i];
            match c {
                b' ' | b'\t' => {
                    i += 1;
                    skipped += 1;
                    gap = true;
                }
                b'(' => {
                    let start = i + 1;
                    let mut j = start;
                    loop {
                        match bytes.get(j) {
                            None => return Err(err_at(line, i, ErrorKind::UnclosedComment)),
                            Some(b')') => break,
                            Some(b'(') => {
                                return Err(err_at(
                                    line,
                                    j,
                                    ErrorKind::Semantic("Nested comment found"),
                                ));
                            }
                            Some(_) => j += 1,
                        }
                    }
                    self.comment = Some((start, j, false));
                    skipped += (j + 1 - i) as u32;
                    gap = true;
                    i = j + 1;
                }
                b';' => {
                    self.comment = Some((i + 1, bytes.len(), true));
                    break;
                }
                _ => {
                    if gap {
                        self.gaps.push((self.buf.len() as u32, skipped));
                        gap = false;
                    }
                    self.buf.push(c.to_ascii_lowercase());
                    i += 1;
                }
            }
        }
        Ok(())
    }

    /// Reads one line into `block`. When `skipping` (inside a false `if` or a
    /// skipped subroutine body) only the O-word is read, as LinuxCNC does, so
    /// errors in skipped code are not reported.
    pub fn read(
        &mut self,
        text: &str,
        line: Span,
        params: &Params,
        block: &mut Block,
        skipping: bool,
    ) -> Result<LineKind> {
        block.clear();
        block.span = line;
        self.clean(text, line)?;
        if self.buf == b"%" {
            return Ok(LineKind::Percent);
        }
        let mut cur = Cur {
            b: &self.buf,
            gaps: &self.gaps,
            i: 0,
            params,
            line,
            depth: 0,
        };
        if cur.peek() == Some(b'/') {
            // The block-delete switch is on in `rs274`, so the line is ignored.
            return Ok(LineKind::Deleted);
        }
        if cur.peek() == Some(b'n') && cur.peek_at(1).is_some_and(|c| c.is_ascii_digit()) {
            cur.i += 1;
            let start = cur.i;
            while cur.peek().is_some_and(|c| c.is_ascii_digit() || c == b'.') {
                cur.i += 1;
            }
            let digits = std::str::from_utf8(&cur.b[start..cur.i]).unwrap_or("");
            let v: f64 = digits
                .parse()
                .map_err(|_| cur.err(ErrorKind::BadNumberFormat(digits.into())))?;
            if v > 99_999_999.0 {
                return Err(cur.err(ErrorKind::LineNumberTooLarge));
            }
            block.n = Some(v as i64);
            block.n_digits = digits.len().min(255) as u8;
        }
        if cur.peek() == Some(b'o') {
            block.empty = false;
            // A program-name line (`O1234 (PART)`) yields nothing, comment included.
            read_oword(&mut cur, block, skipping)?;
            return Ok(LineKind::Block);
        }
        if skipping {
            return Ok(LineKind::Block);
        }
        while let Some(c) = cur.peek() {
            block.empty = false;
            if c == b'#' {
                read_assignment(&mut cur, block)?;
            } else if c.is_ascii_lowercase() {
                read_word(&mut cur, block)?;
            } else {
                return Err(cur.err(ErrorKind::BadCharacter));
            }
        }
        if let Some((start, end, semi)) = self.comment {
            block.empty = false;
            // Both ends are at ASCII bytes of a str, so this is valid UTF-8.
            take_comment(block, text[start..end].to_owned(), semi);
        }
        Ok(LineKind::Block)
    }
}

/// Files a comment: `(PRINT,…)` goes to `prints`, everything else to `comment`.
fn take_comment(block: &mut Block, text: String, semi: bool) {
    let lower = text.trim_start().get(..6).map(|s| s.to_ascii_lowercase());
    if !semi && lower.as_deref() == Some("print,") {
        block.prints.push(text);
        return;
    }
    // Semicolon comments are tagged with a leading NUL so `interp` can tell
    // them from parenthesised ones (2.9 and 2.10 treat them differently).
    block.comment = Some(if semi { format!("\0{text}") } else { text });
}

fn err_at(line: Span, i: usize, kind: ErrorKind) -> GcodeError {
    let col = i as u32 + 1;
    GcodeError::new(
        kind,
        Span {
            start: line.start + i,
            len: 1,
            col,
            ..line
        },
    )
}

/// `#n=expr` or `#<name>=expr`.
fn read_assignment(cur: &mut Cur, block: &mut Block) -> Result<()> {
    cur.i += 1; // '#'
    let target = if cur.peek() == Some(b'<') {
        Target::Named(expr::read_name(cur)?)
    } else {
        let v = expr::read_real_value(cur)?;
        Target::Numbered(expr::param_index(cur, v)?)
    };
    if cur.peek() != Some(b'=') {
        return Err(cur.err(ErrorKind::EqualSignMissing));
    }
    cur.i += 1;
    let v = expr::read_real_value(cur)?;
    block.assigns.push((target, v));
    Ok(())
}

/// One address word: letter and value.
fn read_word(cur: &mut Cur, block: &mut Block) -> Result<()> {
    let c = cur.b[cur.i];
    let span = cur.span_here();
    cur.i += 1;
    match c {
        b'g' => {
            let v = expr::read_real_value(cur)?;
            let code = (v * 10.0).round();
            if !(0.0..=9999.0).contains(&code) || (v * 10.0 - code).abs() > 1e-4 {
                return Err(GcodeError::new(ErrorKind::UnknownGCode, span));
            }
            let code = code as u16;
            let group =
                g_group(code).ok_or_else(|| GcodeError::new(ErrorKind::UnknownGCode, span))?;
            match block.g[group] {
                // LinuxCNC lets G80 share a line with another motion code, which wins.
                Some((800, _)) if group == 1 => block.g[group] = Some((code, span.col)),
                Some(_) if group == 1 && code == 800 => {}
                Some(_) => return Err(GcodeError::new(ErrorKind::TwoGCodesSameGroup, span)),
                None => block.g[group] = Some((code, span.col)),
            }
        }
        b'm' => {
            let v = expr::read_real_value(cur)?;
            let code = v.round();
            if (v - code).abs() > 1e-4 {
                return Err(GcodeError::new(ErrorKind::NonInteger, span));
            }
            if !(0.0..=199.0).contains(&code) {
                return Err(GcodeError::new(ErrorKind::MCodeTooLarge(code), span));
            }
            let code = code as u16;
            let group = m_group(code)
                .ok_or_else(|| GcodeError::new(ErrorKind::UnknownMCode(code), span))?;
            if block.m[group].is_some() {
                return Err(GcodeError::new(ErrorKind::TwoMCodesSameGroup, span));
            }
            block.m_count += 1;
            if block.m_count > 5 {
                return Err(GcodeError::new(ErrorKind::TooManyMCodes, span));
            }
            block.m[group] = Some((code, span.col));
        }
        b'a'..=b'f' | b'h'..=b'l' | b'p'..=b'z' => {
            let v = if c == b'f' || c == b'x' || c == b'y' || c == b'z' {
                // Fast path: CAM output is mostly plain numbers on these words.
                match number::fast_number(cur) {
                    Some(v) => v,
                    None => expr::read_real_value(cur)?,
                }
            } else {
                expr::read_real_value(cur)?
            };
            let k = letter_index(c);
            if block.present & (1 << k) != 0 {
                return Err(GcodeError::new(
                    ErrorKind::MultipleWords(c.to_ascii_uppercase() as char),
                    span,
                ));
            }
            block.words[k] = v;
            block.present |= 1 << k;
            block.word_col[k] = span.col;
        }
        b'n' => {
            return Err(GcodeError::new(
                ErrorKind::Semantic("Line number (N word) is not first on the line"),
                span,
            ));
        }
        _ => return Err(GcodeError::new(ErrorKind::UnknownWord(c as char), span)),
    }
    Ok(())
}

/// `o<name> keyword [args]` or `o123 keyword [args]`.
fn read_oword(cur: &mut Cur, block: &mut Block, skipping: bool) -> Result<()> {
    let span = cur.span_here();
    cur.i += 1;
    let name = if cur.peek() == Some(b'<') {
        expr::read_name(cur)?
    } else if skipping && !cur.peek().is_some_and(|c| c.is_ascii_digit()) {
        // A computed name (`o#<n> call`) cannot be evaluated in skipped
        // code, and cannot start a block either: not an O-word of interest.
        return Ok(());
    } else {
        let v = expr::read_real_value(cur)?;
        if v < 0.0 || (v - v.round()).abs() > 1e-4 {
            return Err(GcodeError::new(ErrorKind::NonInteger, span));
        }
        format!("{}", v.round() as i64)
    };
    let rest = &cur.b[cur.i..];
    let kw_len = rest.iter().take_while(|c| c.is_ascii_lowercase()).count();
    let kw = &rest[..kw_len];
    // "endsub", "endwhile" etc. may be followed by letters of an expression
    // only via '['; the keyword is the longest known prefix.
    const KEYWORDS: &[&[u8]] = &[
        b"endrepeat",
        b"endwhile",
        b"continue",
        b"endsub",
        b"elseif",
        b"repeat",
        b"return",
        b"endif",
        b"break",
        b"while",
        b"else",
        b"call",
        b"sub",
        b"do",
        b"if",
    ];
    let Some(k) = KEYWORDS.iter().find(|k| kw.starts_with(k)) else {
        if skipping {
            return Ok(());
        }
        if rest.is_empty() {
            // `O1234` / `O<name>` alone names the program; LinuxCNC ignores it.
            return Ok(());
        }
        return Err(GcodeError::new(ErrorKind::UnknownWord('o'), span));
    };
    cur.i += k.len();
    if skipping {
        // Arguments of skipped lines are not evaluated (they may name
        // parameters that do not exist yet); the caller re-reads the line if
        // it turns out to be the one it was looking for.
        let kind = match *k {
            b"sub" => OKind::Sub,
            b"endsub" => OKind::EndSub(None),
            b"return" => OKind::Return(None),
            b"call" => OKind::Call(Vec::new()),
            b"do" => OKind::Do,
            b"while" => OKind::While(0.0),
            b"endwhile" => OKind::EndWhile,
            b"if" => OKind::If(0.0),
            b"elseif" => OKind::ElseIf(0.0),
            b"else" => OKind::Else,
            b"endif" => OKind::EndIf,
            b"repeat" => OKind::Repeat(0.0),
            b"endrepeat" => OKind::EndRepeat,
            b"break" => OKind::Break,
            _ => OKind::Continue,
        };
        block.o = Some(OWord { name, kind });
        return Ok(());
    }
    let opt_value = |cur: &mut Cur| -> Result<Option<f64>> {
        if cur.peek() == Some(b'[') {
            Ok(Some(expr::read_real_value(cur)?))
        } else {
            Ok(None)
        }
    };
    let need_value = |cur: &mut Cur| -> Result<f64> {
        if cur.peek() != Some(b'[') {
            return Err(cur.err(ErrorKind::Semantic(
                "Left bracket missing after O-word keyword",
            )));
        }
        expr::read_real_value(cur)
    };
    let kind = match *k {
        b"sub" => OKind::Sub,
        b"endsub" => OKind::EndSub(opt_value(cur)?),
        b"return" => OKind::Return(opt_value(cur)?),
        b"call" => {
            let mut args = Vec::new();
            while cur.peek() == Some(b'[') {
                args.push(expr::read_real_value(cur)?);
            }
            OKind::Call(args)
        }
        b"do" => OKind::Do,
        b"while" => OKind::While(need_value(cur)?),
        b"endwhile" => OKind::EndWhile,
        b"if" => OKind::If(need_value(cur)?),
        b"elseif" => OKind::ElseIf(need_value(cur)?),
        b"else" => OKind::Else,
        b"endif" => OKind::EndIf,
        b"repeat" => OKind::Repeat(need_value(cur)?),
        b"endrepeat" => OKind::EndRepeat,
        b"break" => OKind::Break,
        _ => OKind::Continue,
    };
    if cur.peek().is_some() {
        return Err(cur.err(ErrorKind::Semantic("Extra characters after O-word command")));
    }
    block.o = Some(OWord { name, kind });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<Block> {
        let params = Params::default();
        let mut b = Block::default();
        let span = Span {
            len: text.len(),
            line: 1,
            col: 1,
            ..Span::default()
        };
        Reader::default().read(text, span, &params, &mut b, false)?;
        Ok(b)
    }

    #[test]
    fn words_and_comments() {
        let b = read("N10 g1 X 1.5 y-2 F[2*3] (note) ").unwrap();
        assert_eq!(b.n, Some(10));
        assert_eq!(b.g(1), Some(10));
        assert_eq!(b.word(b'x'), Some(1.5));
        assert_eq!(b.word(b'y'), Some(-2.0));
        assert_eq!(b.word(b'f'), Some(6.0));
        assert_eq!(b.comment.as_deref(), Some("note"));
    }

    #[test]
    fn errors_carry_columns() {
        let e = read("g1 x1 x2").unwrap_err();
        assert_eq!(e.kind, ErrorKind::MultipleWords('X'));
        assert_eq!(e.span.col, 7);
        assert_eq!(
            read("g1 (open").unwrap_err().kind,
            ErrorKind::UnclosedComment
        );
        assert_eq!(
            read("g0 g1").unwrap_err().kind,
            ErrorKind::TwoGCodesSameGroup
        );
        assert_eq!(read("x1 $").unwrap_err().kind, ErrorKind::BadCharacter);
    }

    #[test]
    fn owords() {
        let b = read("o<Foo Bar> call [1] [2+1]").unwrap();
        let o = b.o.unwrap();
        assert_eq!(o.name, "foobar");
        assert_eq!(o.kind, OKind::Call(vec![1.0, 3.0]));
        assert_eq!(
            read("o100 while [1 lt 2]").unwrap().o.unwrap().kind,
            OKind::While(1.0)
        );
    }
}
