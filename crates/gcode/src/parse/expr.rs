//! Values and `[ ]` expressions, evaluated while reading (RS274 has no
//! deferred evaluation): numbers, `#` parameters, unary functions, binary
//! operators with LinuxCNC's precedence (`**`; `* / MOD`; `+ -`;
//! `EQ NE GT GE LT LE`; `AND OR XOR`), left to right within a level.
//! Trigonometry is in degrees, as RS274 defines it.

use super::Cur;
use crate::error::{ErrorKind, Result};
use crate::params::MAX_PARAMETERS;

#[derive(Clone, Copy, PartialEq)]
enum Op {
    Pow,
    Mul,
    Div,
    Mod,
    Add,
    Sub,
    Eq,
    Ne,
    Gt,
    Ge,
    Lt,
    Le,
    And,
    Or,
    Xor,
}

impl Op {
    fn precedence(self) -> u8 {
        match self {
            Op::Pow => 4,
            Op::Mul | Op::Div | Op::Mod => 3,
            Op::Add | Op::Sub => 2,
            Op::Eq | Op::Ne | Op::Gt | Op::Ge | Op::Lt | Op::Le => 1,
            Op::And | Op::Or | Op::Xor => 0,
        }
    }
}

/// A real value: number, parameter, `[expression]`, unary function, or a
/// signed one of those.
pub(crate) fn read_real_value(cur: &mut Cur) -> Result<f64> {
    // Recursion is bounded so that hostile input (`[[[[…`, `####…1`) ends in
    // an error, not a stack overflow.
    if cur.depth >= MAX_DEPTH {
        return Err(cur.err(ErrorKind::NestingTooDeep(MAX_DEPTH)));
    }
    cur.depth += 1;
    let v = read_value_inner(cur);
    cur.depth -= 1;
    v
}

/// Deepest nesting of values in one line.
const MAX_DEPTH: u32 = 256;

fn read_value_inner(cur: &mut Cur) -> Result<f64> {
    match cur.peek() {
        Some(b'[') => read_expression(cur),
        Some(b'#') => read_parameter(cur),
        Some(b'-') if !next_is_digit(cur) => {
            cur.i += 1;
            Ok(-read_real_value(cur)?)
        }
        Some(b'+') if !next_is_digit(cur) => {
            cur.i += 1;
            read_real_value(cur)
        }
        Some(c) if c.is_ascii_lowercase() => read_unary(cur),
        _ => read_number(cur),
    }
}

fn next_is_digit(cur: &Cur) -> bool {
    cur.peek_at(1)
        .is_some_and(|c| c.is_ascii_digit() || c == b'.')
}

fn read_number(cur: &mut Cur) -> Result<f64> {
    match super::number::parse_decimal(&cur.b[cur.i..]) {
        Some((v, n)) => {
            cur.i += n;
            Ok(v)
        }
        None => {
            // LinuxCNC quotes the text it failed on (up to the next letter).
            let rest = &cur.b[cur.i..];
            let len = rest
                .iter()
                .take_while(|c| !c.is_ascii_lowercase() && **c != b']')
                .count();
            let text = String::from_utf8_lossy(&rest[..len]).into_owned();
            Err(cur.err(ErrorKind::BadNumberFormat(text)))
        }
    }
}

/// `[ value (op value)* ]`, by precedence climbing.
fn read_expression(cur: &mut Cur) -> Result<f64> {
    cur.i += 1; // '['
    let v = read_binary(cur, 0)?;
    if cur.peek() != Some(b']') {
        return Err(cur.err(ErrorKind::UnclosedExpression));
    }
    cur.i += 1;
    Ok(v)
}

fn read_binary(cur: &mut Cur, min_prec: u8) -> Result<f64> {
    let mut lhs = read_real_value(cur)?;
    loop {
        let save = cur.i;
        let Some(op) = read_op(cur)? else { break };
        if op.precedence() < min_prec {
            cur.i = save;
            break;
        }
        // All levels are left-associative.
        let rhs = read_binary(cur, op.precedence() + 1)?;
        lhs = apply(cur, op, lhs, rhs)?;
    }
    Ok(lhs)
}

fn read_op(cur: &mut Cur) -> Result<Option<Op>> {
    let Some(c) = cur.peek() else {
        return Err(cur.err(ErrorKind::UnclosedExpression));
    };
    let (op, len) = match c {
        b']' => return Ok(None),
        b'*' if cur.peek_at(1) == Some(b'*') => (Op::Pow, 2),
        b'*' => (Op::Mul, 1),
        b'/' => (Op::Div, 1),
        b'+' => (Op::Add, 1),
        b'-' => (Op::Sub, 1),
        _ if cur.at(b"mod") => (Op::Mod, 3),
        _ if cur.at(b"eq") => (Op::Eq, 2),
        _ if cur.at(b"ne") => (Op::Ne, 2),
        _ if cur.at(b"gt") => (Op::Gt, 2),
        _ if cur.at(b"ge") => (Op::Ge, 2),
        _ if cur.at(b"lt") => (Op::Lt, 2),
        _ if cur.at(b"le") => (Op::Le, 2),
        _ if cur.at(b"and") => (Op::And, 3),
        _ if cur.at(b"or") => (Op::Or, 2),
        _ if cur.at(b"xor") => (Op::Xor, 3),
        _ => return Err(cur.err(ErrorKind::UnknownOperation)),
    };
    cur.i += len;
    Ok(Some(op))
}

/// LinuxCNC compares with a fixed tolerance (`TOLERANCE_EQUAL`).
const EQ_TOL: f64 = 0.0001;

fn apply(cur: &Cur, op: Op, a: f64, b: f64) -> Result<f64> {
    let t = |x: bool| if x { 1.0 } else { 0.0 };
    Ok(match op {
        Op::Pow => {
            if a < 0.0 && b.fract() != 0.0 {
                return Err(cur.err(ErrorKind::NegativePower));
            }
            a.powf(b)
        }
        Op::Mul => a * b,
        Op::Div => {
            if b == 0.0 {
                return Err(cur.err(ErrorKind::DivideByZero));
            }
            a / b
        }
        Op::Mod => {
            // Result has the sign of the divisor's absolute value: 0 ≤ r < |b|.
            let r = a % b;
            if r < 0.0 { r + b.abs() } else { r }
        }
        Op::Add => a + b,
        Op::Sub => a - b,
        Op::Eq => t((a - b).abs() < EQ_TOL),
        Op::Ne => t((a - b).abs() >= EQ_TOL),
        Op::Gt => t(a > b),
        Op::Ge => t((a - b).abs() < EQ_TOL || a >= b),
        Op::Lt => t(a < b),
        Op::Le => t((a - b).abs() < EQ_TOL || a <= b),
        Op::And => t(a != 0.0 && b != 0.0),
        Op::Or => t(a != 0.0 || b != 0.0),
        Op::Xor => t((a != 0.0) != (b != 0.0)),
    })
}

/// Unary functions; `ATAN[y]/[x]` takes two; `EXISTS[#p]` tests a parameter.
fn read_unary(cur: &mut Cur) -> Result<f64> {
    const NAMES: &[&[u8]] = &[
        b"abs", b"acos", b"asin", b"atan", b"cos", b"exp", b"exists", b"fix", b"fup", b"ln",
        b"round", b"sin", b"sqrt", b"tan",
    ];
    let Some(name) = NAMES
        .iter()
        .copied()
        .filter(|n| cur.at(n))
        .max_by_key(|n| n.len())
    else {
        let c = cur.peek().unwrap_or(b'?');
        return Err(cur.err(ErrorKind::UnknownWord(c.to_ascii_uppercase() as char)));
    };
    cur.i += name.len();
    if cur.peek() != Some(b'[') {
        return Err(cur.err(ErrorKind::Semantic(
            "Left bracket missing after unary operation name",
        )));
    }
    if name == b"exists" {
        return read_exists(cur);
    }
    let a = read_expression(cur)?;
    Ok(match name {
        b"abs" => a.abs(),
        b"acos" => {
            if !(-1.0..=1.0).contains(&a) {
                return Err(cur.err(ErrorKind::AcosRange));
            }
            to_degrees(a.acos())
        }
        b"asin" => {
            if !(-1.0..=1.0).contains(&a) {
                return Err(cur.err(ErrorKind::AsinRange));
            }
            to_degrees(a.asin())
        }
        b"atan" => {
            if cur.peek() != Some(b'/') {
                return Err(cur.err(ErrorKind::AtanMissingSlash));
            }
            cur.i += 1;
            if cur.peek() != Some(b'[') {
                return Err(cur.err(ErrorKind::AtanSlashMissingBracket));
            }
            let x = read_expression(cur)?;
            to_degrees(a.atan2(x))
        }
        b"cos" => to_radians(a).cos(),
        b"exp" => a.exp(),
        b"fix" => a.floor(),
        b"fup" => a.ceil(),
        b"ln" => {
            if a <= 0.0 {
                return Err(cur.err(ErrorKind::NegativeLn));
            }
            a.ln()
        }
        b"round" => a.round(),
        b"sin" => to_radians(a).sin(),
        b"sqrt" => {
            if a < 0.0 {
                return Err(cur.err(ErrorKind::NegativeSqrt));
            }
            a.sqrt()
        }
        _ => to_radians(a).tan(),
    })
}

/// The low part of π (π − `PI` as f64), for products accurate beyond f64.
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;

/// Degrees to radians as LinuxCNC computes it, `(x · π) / 180` in long
/// double: emulated with an error-free product so the result is the
/// correctly rounded one, not `x · (π/180)` (which can differ in the last
/// bit and flip a printed `%.4f` digit).
fn to_radians(x: f64) -> f64 {
    use std::f64::consts::PI;
    let hi = x * PI;
    let lo = x.mul_add(PI, -hi) + x * PI_LO;
    let q = hi / 180.0;
    let r = (-q).mul_add(180.0, hi) + lo;
    q + r / 180.0
}

/// Radians to degrees, `(x · 180) / π` in long double, emulated likewise.
fn to_degrees(x: f64) -> f64 {
    use std::f64::consts::PI;
    let hi = x * 180.0;
    let lo = x.mul_add(180.0, -hi);
    let q = hi / PI;
    let r = (-q).mul_add(PI, hi) + lo - q * PI_LO;
    q + r / PI
}

/// `EXISTS[#<name>]` / `EXISTS[#n]`: 1 when the parameter is defined.
fn read_exists(cur: &mut Cur) -> Result<f64> {
    cur.i += 1; // '['
    if cur.peek() != Some(b'#') {
        return Err(cur.err(ErrorKind::Semantic("Expected # reading parameter")));
    }
    cur.i += 1;
    let found = if cur.peek() == Some(b'<') {
        let name = read_name(cur)?;
        cur.params.named(&name).is_some()
    } else {
        let v = read_real_value(cur)?;
        v >= 1.0 && v < MAX_PARAMETERS as f64
    };
    if cur.peek() != Some(b']') {
        return Err(cur.err(ErrorKind::ExpectedCloseBracketParam));
    }
    cur.i += 1;
    Ok(if found { 1.0 } else { 0.0 })
}

/// `<name>` after `#` or `o`: lowercased, whitespace already removed.
pub(crate) fn read_name(cur: &mut Cur) -> Result<String> {
    cur.i += 1; // '<'
    let start = cur.i;
    while let Some(c) = cur.peek() {
        if c == b'>' {
            let name = String::from_utf8_lossy(&cur.b[start..cur.i]).into_owned();
            cur.i += 1;
            return Ok(name);
        }
        cur.i += 1;
    }
    Err(cur.err(ErrorKind::NamedParamNotTerminated))
}

/// Converts a value to a parameter number, checking the range.
pub(crate) fn param_index(cur: &Cur, v: f64) -> Result<usize> {
    let n = v.round();
    if (v - n).abs() > 1e-4 {
        return Err(cur.err(ErrorKind::NonInteger));
    }
    if n < 1.0 || n >= MAX_PARAMETERS as f64 {
        return Err(cur.err(ErrorKind::ParameterOutOfRange));
    }
    Ok(n as usize)
}

/// `#n`, `##n`, `#[expr]` or `#<name>`.
fn read_parameter(cur: &mut Cur) -> Result<f64> {
    cur.i += 1; // '#'
    if cur.peek() == Some(b'<') {
        let name = read_name(cur)?;
        return cur
            .params
            .named(&name)
            .ok_or_else(|| cur.err(ErrorKind::NamedParamUndefined(name)));
    }
    let v = read_real_value(cur)?;
    let n = param_index(cur, v)?;
    // `param_index` checked the range, so `get` succeeds.
    Ok(cur.params.get(n).unwrap_or(0.0))
}

#[cfg(test)]
mod tests {
    use crate::params::Params;
    use crate::span::Span;

    fn eval(s: &str, params: &Params) -> crate::error::Result<f64> {
        let b: Vec<u8> = s
            .bytes()
            .filter(|c| *c != b' ')
            .map(|c| c.to_ascii_lowercase())
            .collect();
        let gaps: Vec<(u32, u32)> = Vec::new();
        let mut cur = super::Cur {
            b: &b,
            gaps: &gaps,
            i: 0,
            params,
            line: Span::default(),
            depth: 0,
        };
        let v = super::read_real_value(&mut cur)?;
        assert_eq!(cur.i, b.len(), "trailing input in {s}");
        Ok(v)
    }

    #[test]
    fn precedence_and_functions() {
        let p = Params::default();
        let cases = [
            ("[1+2*3**2]", 19.0),
            ("[-2**2]", 4.0),
            ("[1 - - 2]", 3.0),
            ("[10 mod 3]", 1.0),
            ("[-7 mod 3]", 2.0),
            ("[2 eq 2]", 1.0),
            ("[1 lt 2 and 3 gt 4]", 0.0),
            ("[1 or 0 xor 1]", 0.0),
            ("[8/2/2]", 2.0),
            ("atan[1]/[1]", 45.0),
            ("sqrt[16]", 4.0),
            ("fix[-1.5]", -2.0),
            ("fup[1.2]", 2.0),
            ("round[2.5]", 3.0),
            ("abs[-3]", 3.0),
            ("exists[#1]", 1.0),
            ("exists[#<nope>]", 0.0),
        ];
        for (s, want) in cases {
            let got = eval(s, &p).unwrap();
            assert!((got - want).abs() < 1e-12, "{s}: {got} != {want}");
        }
        assert!((eval("sin[30]", &p).unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_crash() {
        let p = Params::default();
        let deep = format!("{}1{}", "[".repeat(100_000), "]".repeat(100_000));
        assert_eq!(
            eval(&deep, &p).unwrap_err().kind,
            crate::error::ErrorKind::NestingTooDeep(256)
        );
        let hashes = format!("{}1", "#".repeat(100_000));
        assert!(eval(&hashes, &p).is_err());
        assert!(eval(&"-".repeat(100_000), &p).is_err());
    }

    #[test]
    fn errors() {
        let p = Params::default();
        use crate::error::ErrorKind as K;
        assert_eq!(eval("[1/0]", &p).unwrap_err().kind, K::DivideByZero);
        assert_eq!(eval("[1+2", &p).unwrap_err().kind, K::UnclosedExpression);
        assert_eq!(eval("sqrt[-1]", &p).unwrap_err().kind, K::NegativeSqrt);
        assert_eq!(eval("#0", &p).unwrap_err().kind, K::ParameterOutOfRange);
        assert_eq!(
            eval("#<x>", &p).unwrap_err().kind,
            K::NamedParamUndefined("x".into())
        );
        assert_eq!(
            eval("exists[#<foo]", &p).unwrap_err().kind,
            K::NamedParamNotTerminated
        );
    }
}
