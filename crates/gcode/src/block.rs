//! One parsed block (line): its words with values already evaluated, its
//! comment, its parameter assignments and its O-word, plus the modal-group
//! tables that say which G and M codes may share a line.
//!
//! G codes are stored as ten times their number (`G38.2` → 382), as LinuxCNC does.

use crate::span::Span;

/// Number of G modal groups LinuxCNC defines (0–15).
pub const G_GROUPS: usize = 16;
/// Number of M modal groups LinuxCNC defines (0–10).
pub const M_GROUPS: usize = 11;

/// Modal group of a G code (×10), `None` when LinuxCNC has no such code.
pub fn g_group(code: u16) -> Option<usize> {
    Some(match code {
        40 | 100 | 280 | 281 | 300 | 301 | 520 | 530 | 920 | 921 | 922 | 923 => 0,
        0
        | 10
        | 20
        | 30
        | 50
        | 51
        | 52
        | 53
        | 330
        | 331
        | 382..=385
        | 730
        | 740
        | 760
        | 800..=890
        | 700
        | 710
        | 711
        | 720
        | 721 => 1,
        170 | 171 | 180 | 181 | 190 | 191 => 2,
        900 | 910 => 3,
        901 | 911 => 4,
        930 | 940 | 950 => 5,
        200 | 210 => 6,
        400 | 410 | 411 | 420 | 421 => 7,
        430 | 431 | 432 | 490 => 8,
        980 | 990 => 10,
        540 | 550 | 560 | 570 | 580 | 590 | 591 | 592 | 593 => 12,
        610 | 611 | 640 => 13,
        960 | 970 => 14,
        70 | 80 => 15,
        _ => return None,
    })
}

/// Modal group of an M code, `None` when LinuxCNC has no such code.
pub fn m_group(code: u16) -> Option<usize> {
    Some(match code {
        0 | 1 | 2 | 30 | 60 => 4,
        6 | 61 => 6,
        3 | 4 | 5 | 19 => 7,
        7..=9 => 8,
        48..=53 => 9,
        62..=68 => 5,
        70..=73 => 5,
        100..=199 => 10,
        98 | 99 => 4,
        _ => return None,
    })
}

/// Index of an address letter in [`Block::words`] (`a` = 0 … `z` = 25).
#[inline]
pub fn letter_index(c: u8) -> usize {
    (c - b'a') as usize
}

/// What an O-word line says.
#[derive(Debug, Clone, PartialEq)]
pub enum OKind {
    Sub,
    EndSub(Option<f64>),
    Call(Vec<f64>),
    Return(Option<f64>),
    Do,
    While(f64),
    EndWhile,
    If(f64),
    ElseIf(f64),
    Else,
    EndIf,
    Repeat(f64),
    EndRepeat,
    Break,
    Continue,
}

/// An O-word: its name (number printed as LinuxCNC does, or the `<name>` text) and keyword.
#[derive(Debug, Clone, PartialEq)]
pub struct OWord {
    pub name: String,
    pub kind: OKind,
}

/// Where a parameter assignment goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    Numbered(usize),
    Named(String),
}

/// A parsed block. Reused from line to line, so it owns its buffers.
#[derive(Debug, Clone, Default)]
pub struct Block {
    /// Span of the whole line.
    pub span: Span,
    /// N word, if any.
    pub n: Option<i64>,
    /// How many digits the N word was written with (leading zeros count).
    pub n_digits: u8,
    /// G code (×10) per modal group, with the column of its word (kept
    /// small: the block is reset for every line).
    pub g: [Option<(u16, u32)>; G_GROUPS],
    /// M code per modal group, with the column of its word.
    pub m: [Option<(u16, u32)>; M_GROUPS],
    /// Number of M words (LinuxCNC allows at most 5).
    pub m_count: u8,
    /// Value of each address letter `a`…`z` other than g, m, n, o.
    pub words: [f64; 26],
    /// Bit `i` set when letter `i` is present: clearing a block for the next
    /// line resets one word instead of 26 options.
    pub present: u32,
    /// Column (1-based) of each word, for diagnostics.
    pub word_col: [u32; 26],
    /// The last comment of the line (LinuxCNC keeps only the last), raw text.
    pub comment: Option<String>,
    /// Parameter assignments, applied after the whole line is read.
    pub assigns: Vec<(Target, f64)>,
    /// O-word, if the line is a control line.
    pub o: Option<OWord>,
    /// Texts of `(PRINT,…)`/`(LOG,…)` style comments, in order (not canonical output).
    pub prints: Vec<String>,
    /// True when the line holds nothing to execute.
    pub empty: bool,
}

impl Block {
    /// Resets for reuse, keeping buffer capacity.
    pub fn clear(&mut self) {
        self.n = None;
        self.g = [None; G_GROUPS];
        self.m = [None; M_GROUPS];
        self.m_count = 0;
        self.present = 0;
        self.comment = None;
        self.assigns.clear();
        self.o = None;
        self.prints.clear();
        self.empty = true;
    }

    /// Value of an address letter.
    #[inline]
    pub fn word(&self, c: u8) -> Option<f64> {
        let i = letter_index(c);
        if self.present & (1 << i) != 0 {
            Some(self.words[i])
        } else {
            None
        }
    }

    /// Whether an address letter is present.
    #[inline]
    pub fn has(&self, c: u8) -> bool {
        self.present & (1 << letter_index(c)) != 0
    }

    /// Span of the word for letter `c`, or of the line when it has none.
    pub fn word_span(&self, c: u8) -> Span {
        if self.has(c) {
            let col = self.word_col[letter_index(c)];
            Span {
                start: self.span.start + col as usize - 1,
                len: 1,
                col,
                ..self.span
            }
        } else {
            self.span
        }
    }

    /// G code of a group.
    #[inline]
    pub fn g(&self, group: usize) -> Option<u16> {
        self.g[group].map(|(c, _)| c)
    }

    /// M code of a group.
    #[inline]
    pub fn m(&self, group: usize) -> Option<u16> {
        self.m[group].map(|(c, _)| c)
    }

    /// Whether any of X Y Z A B C (U V W) is present.
    pub fn has_axis(&self) -> bool {
        const AXES: u32 = {
            let mut m = 0u32;
            let letters = *b"xyzabcuvw";
            let mut i = 0;
            while i < letters.len() {
                m |= 1 << (letters[i] - b'a');
                i += 1;
            }
            m
        };
        self.present & AXES != 0
    }
}
