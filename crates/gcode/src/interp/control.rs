//! Program flow: O-word subroutines (`sub`/`endsub`/`call`/`return`, in the
//! program or in `NAME.ngc` files on the search path), `if`/`elseif`/`else`,
//! `while`, `do`…`while`, `repeat`, `break`/`continue`, and the `%` and
//! end-of-file rules.
//!
//! Nothing is parsed ahead: a loop or call remembers the byte offset of a
//! line and jumps back to it; skipped code is scanned for O-words only.

use std::collections::HashMap;

use super::Interpreter;
use crate::block::OKind;
use crate::canon::Op;
use crate::error::{ErrorKind, GcodeError, Result};
use crate::source::Cursor;
use crate::span::Span;

/// Deepest subroutine nesting, as LinuxCNC (`INTERP_SUB_ROUTINE_LEVELS`).
const MAX_CALL_DEPTH: usize = 10;

#[derive(Debug, Clone, Copy, PartialEq)]
enum LoopKind {
    While,
    Do,
    Repeat(u64),
    If,
}

#[derive(Debug, Clone)]
struct Loop {
    name: String,
    kind: LoopKind,
    /// For `while`: the `while` line; `do`/`repeat`: the first body line.
    start: Cursor,
}

#[derive(Debug, Clone)]
struct Frame {
    file: usize,
    ret: Cursor,
    saved: [f64; 30],
    loops: usize,
}

/// What skipped lines are scanned for.
#[derive(Debug, Clone, PartialEq)]
enum Skip {
    /// `endsub` of a definition being stepped over.
    EndSub(String),
    /// The next `elseif`/`else`/`endif` of a not-taken `if` branch.
    Branch(String),
    /// `endif`, after a taken branch.
    EndIf(String),
    /// The end of a loop left by `break` or a false `while`.
    LoopEnd(String),
}

/// O-word bookkeeping of one interpreter run.
#[derive(Debug, Default)]
pub struct ControlState {
    pub(crate) pending_error: Option<GcodeError>,
    pub(crate) program_started: bool,
    percent_open: bool,
    subs: HashMap<String, (usize, Cursor)>,
    frames: Vec<Frame>,
    loops: Vec<Loop>,
    skip: Option<Skip>,
}

impl ControlState {
    pub(crate) fn skipping(&self) -> bool {
        self.skip.is_some()
    }
}

impl Interpreter<'_> {
    fn cerr(&self, kind: ErrorKind) -> GcodeError {
        GcodeError::new(kind, self.core.span)
    }

    /// Handles an O-word line, or any line while skipping.
    pub(super) fn control(&mut self, line_start: usize) -> Result<()> {
        let Some(o) = self.block.o.take() else {
            return Ok(());
        };
        let line_cursor = Cursor {
            pos: line_start,
            line: self.core.span.line,
        };
        if let Some(skip) = self.ctl.skip.clone() {
            return self.skipped_oword(skip, o.name, o.kind, line_cursor);
        }
        let name = o.name;
        match o.kind {
            OKind::Sub => {
                self.ctl
                    .subs
                    .entry(name.clone())
                    .or_insert((self.file, self.cursor));
                self.ctl.skip = Some(Skip::EndSub(name));
            }
            OKind::EndSub(v) | OKind::Return(v) => self.sub_return(v)?,
            OKind::Call(args) => self.call(&name, &args)?,
            OKind::Do => self.ctl.loops.push(Loop {
                name,
                kind: LoopKind::Do,
                start: self.cursor,
            }),
            OKind::While(c) => {
                let top_do = self
                    .ctl
                    .loops
                    .last()
                    .is_some_and(|l| l.name == name && l.kind == LoopKind::Do);
                if top_do {
                    if c != 0.0 {
                        let start = self
                            .ctl
                            .loops
                            .last()
                            .map(|l| l.start)
                            .unwrap_or(self.cursor);
                        self.cursor = start;
                    } else {
                        self.ctl.loops.pop();
                    }
                } else if c != 0.0 {
                    self.ctl.loops.push(Loop {
                        name,
                        kind: LoopKind::While,
                        start: line_cursor,
                    });
                } else {
                    self.ctl.skip = Some(Skip::LoopEnd(name));
                }
            }
            OKind::EndWhile => {
                let l = self.pop_loop(&name, "endwhile")?;
                self.cursor = l.start;
            }
            OKind::Repeat(n) => {
                let n = n.round();
                if n >= 1.0 {
                    let kind = LoopKind::Repeat(n as u64);
                    self.ctl.loops.push(Loop {
                        name,
                        kind,
                        start: self.cursor,
                    });
                } else {
                    self.ctl.skip = Some(Skip::LoopEnd(name));
                }
            }
            OKind::EndRepeat => self.end_repeat(&name)?,
            OKind::If(c) => {
                self.ctl.loops.push(Loop {
                    name: name.clone(),
                    kind: LoopKind::If,
                    start: line_cursor,
                });
                if c == 0.0 {
                    self.ctl.skip = Some(Skip::Branch(name));
                }
            }
            OKind::ElseIf(_) | OKind::Else => {
                self.find_loop(&name)?;
                self.ctl.skip = Some(Skip::EndIf(name));
            }
            OKind::EndIf => {
                self.pop_loop(&name, "endif")?;
            }
            OKind::Break => {
                let i = self.find_loop(&name)?;
                self.ctl.loops.truncate(i);
                self.ctl.skip = Some(Skip::LoopEnd(name));
            }
            OKind::Continue => {
                let i = self.find_loop(&name)?;
                let l = self.ctl.loops[i].clone();
                match l.kind {
                    LoopKind::While => {
                        self.ctl.loops.truncate(i);
                        self.cursor = l.start;
                    }
                    LoopKind::Do => {
                        self.ctl.loops.truncate(i + 1);
                        self.cursor = l.start;
                    }
                    LoopKind::Repeat(_) => {
                        self.ctl.loops.truncate(i + 1);
                        self.end_repeat(&name)?;
                    }
                    LoopKind::If => {
                        return Err(self.cerr(ErrorKind::Semantic("continue outside a loop")));
                    }
                }
            }
        }
        Ok(())
    }

    fn skipped_oword(&mut self, skip: Skip, name: String, kind: OKind, line: Cursor) -> Result<()> {
        match (&skip, &kind) {
            (Skip::EndSub(n), OKind::EndSub(_)) if *n == name => self.ctl.skip = None,
            (Skip::EndSub(_), OKind::Sub) => {
                return Err(self.cerr(ErrorKind::NestedSub(name)));
            }
            (Skip::Branch(n), OKind::ElseIf(_)) if *n == name => {
                // Re-read the line now that it is live, to evaluate its condition.
                let text = &self.files[self.file].1[line.pos..];
                let end = text.find(['\n', '\r']).unwrap_or(text.len());
                let span = self.core.span;
                self.reader.read(
                    &text[..end],
                    span,
                    &self.core.params,
                    &mut self.block,
                    false,
                )?;
                if let Some(crate::block::OWord {
                    kind: OKind::ElseIf(c),
                    ..
                }) = self.block.o.take()
                    && c != 0.0
                {
                    self.ctl.skip = None;
                }
            }
            (Skip::Branch(n), OKind::Else) if *n == name => self.ctl.skip = None,
            (Skip::Branch(n) | Skip::EndIf(n), OKind::EndIf) if *n == name => {
                self.ctl.skip = None;
                self.pop_loop(&name, "endif")?;
            }
            (Skip::LoopEnd(n), OKind::EndWhile | OKind::EndRepeat | OKind::While(_))
                if *n == name =>
            {
                if let Some(i) = self.ctl.loops.iter().rposition(|l| l.name == name) {
                    self.ctl.loops.truncate(i);
                }
                self.ctl.skip = None;
            }
            (_, OKind::Sub) => {
                // A definition inside skipped code is still a definition.
                self.ctl
                    .subs
                    .entry(name)
                    .or_insert((self.file, self.cursor));
            }
            _ => {}
        }
        Ok(())
    }

    fn find_loop(&self, name: &str) -> Result<usize> {
        self.ctl
            .loops
            .iter()
            .rposition(|l| l.name == name)
            .ok_or_else(|| self.cerr(ErrorKind::NoOpenBlock(name.to_owned())))
    }

    fn pop_loop(&mut self, name: &str, what: &'static str) -> Result<Loop> {
        match self.ctl.loops.pop() {
            Some(l) if l.name == name => Ok(l),
            other => {
                // Not ours: put it back and report the mismatch.
                self.ctl.loops.extend(other);
                Err(self.cerr(ErrorKind::UnmatchedEnd {
                    name: name.to_owned(),
                    keyword: what,
                }))
            }
        }
    }

    fn end_repeat(&mut self, name: &str) -> Result<()> {
        let i = self.find_loop(name)?;
        if let LoopKind::Repeat(n) = self.ctl.loops[i].kind {
            if n > 1 {
                self.ctl.loops[i].kind = LoopKind::Repeat(n - 1);
                self.cursor = self.ctl.loops[i].start;
            } else {
                self.ctl.loops.truncate(i);
            }
            Ok(())
        } else {
            Err(self.cerr(ErrorKind::UnmatchedEnd {
                name: name.to_owned(),
                keyword: "endrepeat",
            }))
        }
    }

    fn call(&mut self, name: &str, args: &[f64]) -> Result<()> {
        if self.ctl.frames.len() >= MAX_CALL_DEPTH {
            return Err(self.cerr(ErrorKind::Semantic("Too many nested subroutine calls")));
        }
        let (file, at) = match self.ctl.subs.get(name) {
            Some(&loc) => loc,
            None => self.find_sub(name)?,
        };
        let saved = self.core.params.locals_1_30();
        self.ctl.frames.push(Frame {
            file: self.file,
            ret: self.cursor,
            saved,
            loops: self.ctl.loops.len(),
        });
        for i in 0..30 {
            self.core
                .params
                .set(i + 1, args.get(i).copied().unwrap_or(0.0));
        }
        self.core.params.push_scope();
        self.file = file;
        self.cursor = at;
        Ok(())
    }

    fn sub_return(&mut self, value: Option<f64>) -> Result<()> {
        let Some(frame) = self.ctl.frames.pop() else {
            return Err(self.cerr(ErrorKind::Semantic("Return or endsub outside a subroutine")));
        };
        self.core.params.restore_1_30(&frame.saved);
        self.core.params.pop_scope();
        if let Some(v) = value {
            self.core.params.set_named("_value", v);
            self.core.params.set_named("_value_returned", 1.0);
        } else {
            self.core.params.set_named("_value", 0.0);
            self.core.params.set_named("_value_returned", 0.0);
        }
        self.ctl.loops.truncate(frame.loops);
        self.file = frame.file;
        self.cursor = frame.ret;
        Ok(())
    }

    /// Scans forward in the current file, then the search path, for `o<name> sub`.
    fn find_sub(&mut self, name: &str) -> Result<(usize, Cursor)> {
        let mut cur = self.cursor;
        let file = self.file;
        let mut block = crate::block::Block::default();
        let mut reader = crate::parse::Reader::default();
        // A subroutine file holds its own subroutine only (LinuxCNC does not
        // look further into it), so only the main program is scanned ahead.
        let text: &str = if file == 0 { &self.files[file].1 } else { "" };
        while let Some(line) = crate::source::next_line(text, &mut cur) {
            let span = line.span(file);
            match reader.read(line.text, span, &self.core.params, &mut block, true) {
                Err(_) => continue,
                // Nothing after the closing `%` belongs to the program.
                Ok(crate::parse::LineKind::Percent) if self.ctl.percent_open => break,
                Ok(_) => {}
            }
            if let Some(o) = &block.o
                && o.kind == OKind::Sub
            {
                self.ctl.subs.entry(o.name.clone()).or_insert((file, cur));
                if o.name == name {
                    return Ok((file, cur));
                }
            }
        }
        for dir in self.core.setup.subroutine_path.clone() {
            let path = dir.join(format!("{name}.ngc"));
            if let Ok(text) = std::fs::read_to_string(&path) {
                let id = self.files.len();
                self.files
                    .push((path.display().to_string(), std::borrow::Cow::Owned(text)));
                let text: &str = &self.files[id].1;
                let mut cur = Cursor::START;
                while let Some(line) = crate::source::next_line(text, &mut cur) {
                    let span = line.span(id);
                    if reader
                        .read(line.text, span, &self.core.params, &mut block, true)
                        .is_err()
                    {
                        continue;
                    }
                    if let Some(o) = &block.o
                        && o.kind == OKind::Sub
                        && o.name == name
                    {
                        self.ctl.subs.insert(name.to_owned(), (id, cur));
                        return Ok((id, cur));
                    }
                }
            }
        }
        let fname = &self.files[file].0;
        Err(self.cerr(ErrorKind::SubNotFound {
            name: name.to_owned(),
            file: fname.clone(),
        }))
    }

    /// A `%` line: the first opens the program, the next ends it.
    pub(super) fn percent(&mut self, span: Span) -> Result<()> {
        self.core.span = span;
        self.core.n = None;
        if !self.ctl.program_started && !self.ctl.percent_open {
            self.ctl.percent_open = true;
            return Ok(());
        }
        if !self.ctl.percent_open {
            // Only a program that opened with `%` may close with one.
            return Err(self.cerr(ErrorKind::BadCharacterUsed('%')));
        }
        if self.ctl.skip.is_some() || !self.ctl.frames.is_empty() {
            return Err(self.cerr(ErrorKind::Semantic(
                "File ended with no percent sign or program end",
            )));
        }
        self.core.emit(Op::Finish);
        self.finish_program();
        Ok(())
    }

    pub(super) fn end_of_file(&mut self) -> Result<()> {
        if self.file != 0 && self.ctl.skip.is_none() {
            return Err(self.cerr(ErrorKind::Semantic(
                "File ended with no percent sign or program end",
            )));
        }
        if let Some(skip) = &self.ctl.skip {
            let name = match skip {
                Skip::EndSub(n) | Skip::Branch(n) | Skip::EndIf(n) | Skip::LoopEnd(n) => n.clone(),
            };
            let fname = &self.files[self.file].0;
            return Err(self.cerr(ErrorKind::EofSeeking {
                file: fname.clone(),
                name,
            }));
        }
        Err(self.cerr(ErrorKind::Semantic(
            "File ended with no percent sign or program end",
        )))
    }
}
