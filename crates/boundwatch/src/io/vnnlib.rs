//! The input box of a VNN-LIB property (the format of the neural-network verification
//! competition): `(declare-const X_0 Real)`, `(assert (<= X_0 0.5))`, `(assert (>= X_0 -0.5))`,
//! also with the constant first, `=`, strict `<`/`>` (read as their closure) and conjunctions
//! `(and …)`, or a disjunction `(or …)` with a single disjunct.
//!
//! Invariant: every real input satisfying the file's input constraints lies in the returned
//! box, also when a bound's decimal text is not a binary float (it is then widened to the
//! neighbouring float outward). Constraints on outputs (`Y_j`) are not part of the box and are
//! skipped; anything that cannot be one box (a disjunction of several input regions, a
//! constraint between two inputs) is an error naming the line.

use crate::check::{check_box, InputError, Result};
use crate::interval::IntervalVec;
use std::path::Path;

/// One s-expression with the line where it starts.
#[derive(Debug, Clone, PartialEq)]
enum Expr {
    Atom(String, usize),
    List(Vec<Expr>, usize),
}

impl Expr {
    fn line(&self) -> usize {
        match self {
            Expr::Atom(_, line) | Expr::List(_, line) => *line,
        }
    }
}

/// Reads the input box from a VNN-LIB file.
pub fn load_vnnlib(path: &Path) -> Result<IntervalVec> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path.display().to_string(), e))?;
    parse_vnnlib(&text, &path.display().to_string())
}

/// Parses the input box of VNN-LIB `text` (finite, lower ≤ upper); `at` names the file in
/// errors.
pub fn parse_vnnlib(text: &str, at: &str) -> Result<IntervalVec> {
    let exprs = parse_exprs(text, at)?;
    let mut inputs: Vec<Option<usize>> = Vec::new(); // declared X_i
    let mut lower: Vec<Option<f64>> = Vec::new();
    let mut upper: Vec<Option<f64>> = Vec::new();
    let err = |line: usize, problem: String| InputError::parse(format!("{at}:{line}"), problem);
    for e in &exprs {
        let Expr::List(items, line) = e else {
            return Err(err(e.line(), "expected a parenthesised command".into()));
        };
        match items.first() {
            Some(Expr::Atom(head, _)) if head == "declare-const" => {
                let (Some(Expr::Atom(name, _)), Some(Expr::Atom(_, _)), 3) = (items.get(1), items.get(2), items.len())
                else {
                    return Err(err(*line, "declare-const needs a name and a sort".into()));
                };
                if let Some(i) = input_index(name, at, *line)? {
                    if inputs.len() <= i {
                        inputs.resize(i + 1, None);
                        lower.resize(i + 1, None);
                        upper.resize(i + 1, None);
                    }
                    inputs[i] = Some(*line);
                }
            }
            Some(Expr::Atom(head, _)) if head == "assert" => {
                if items.len() != 2 {
                    return Err(err(*line, "assert takes one formula".into()));
                }
                let mut bounds = Vec::new();
                collect(&items[1], at, &mut bounds)?;
                for (i, lo, hi, line) in bounds {
                    if i >= inputs.len() || inputs[i].is_none() {
                        return Err(err(line, format!("X_{i} is not declared")));
                    }
                    if let Some(v) = lo {
                        lower[i] = Some(lower[i].map_or(v, |old: f64| old.max(v)));
                    }
                    if let Some(v) = hi {
                        upper[i] = Some(upper[i].map_or(v, |old: f64| old.min(v)));
                    }
                }
            }
            Some(Expr::Atom(head, _)) => return Err(err(*line, format!("unknown command '{head}'"))),
            _ => return Err(err(*line, "expected a command name".into())),
        }
    }
    if inputs.is_empty() {
        return Err(InputError::parse(at, "declares no inputs (declare-const X_0 Real)"));
    }
    let mut lo = Vec::with_capacity(inputs.len());
    let mut hi = Vec::with_capacity(inputs.len());
    for i in 0..inputs.len() {
        if inputs[i].is_none() {
            return Err(InputError::parse(
                at,
                format!("X_{i} is not declared (inputs are X_0 … X_{})", inputs.len() - 1),
            ));
        }
        match (lower[i], upper[i]) {
            (Some(l), Some(u)) if l <= u => {
                lo.push(l);
                hi.push(u);
            }
            (Some(l), Some(u)) => {
                return Err(InputError::parse(
                    at,
                    format!("X_{i}: the lower bound {l} exceeds the upper bound {u} (empty box)"),
                ))
            }
            (None, _) => return Err(InputError::parse(at, format!("X_{i} has no lower bound (assert (>= X_{i} …))"))),
            (_, None) => return Err(InputError::parse(at, format!("X_{i} has no upper bound (assert (<= X_{i} …))"))),
        }
    }
    check_box(at, &lo, &hi, inputs.len())?;
    IntervalVec::new(at, lo, hi)
}

/// `X_i` → Some(i), `Y_j` → None, anything else is an error.
fn input_index(name: &str, at: &str, line: usize) -> Result<Option<usize>> {
    if let Some(rest) = name.strip_prefix("X_") {
        return rest
            .parse::<usize>()
            .map(Some)
            .map_err(|_| InputError::parse(format!("{at}:{line}"), format!("'{name}': expected X_<index>")));
    }
    if name.starts_with("Y_") {
        return Ok(None);
    }
    Err(InputError::parse(format!("{at}:{line}"), format!("'{name}': variables are X_<i> (inputs) or Y_<j> (outputs)")))
}

/// Bounds (input, lower, upper, line) implied by `formula` for one box; output constraints
/// yield nothing.
fn collect(formula: &Expr, at: &str, out: &mut Vec<(usize, Option<f64>, Option<f64>, usize)>) -> Result<()> {
    let err = |line: usize, problem: String| InputError::parse(format!("{at}:{line}"), problem);
    let Expr::List(items, line) = formula else {
        return Err(err(formula.line(), "expected a formula in parentheses".into()));
    };
    let Some(Expr::Atom(op, _)) = items.first() else {
        return Err(err(*line, "expected an operator".into()));
    };
    match op.as_str() {
        "and" => {
            for f in &items[1..] {
                collect(f, at, out)?;
            }
            Ok(())
        }
        "or" => {
            let mut parts = Vec::new();
            for f in &items[1..] {
                let mut inner = Vec::new();
                collect(f, at, &mut inner)?;
                parts.push(inner);
            }
            let with_inputs: Vec<_> = parts.into_iter().filter(|p| !p.is_empty()).collect();
            match with_inputs.len() {
                0 => Ok(()),
                1 => {
                    out.extend(with_inputs.into_iter().flatten());
                    Ok(())
                }
                k => Err(err(
                    *line,
                    format!(
                        "a disjunction of {k} input regions is not one box (split the property into one file per \
                         region)"
                    ),
                )),
            }
        }
        "<=" | "<" | ">=" | ">" | "=" => {
            if items.len() != 3 {
                return Err(err(*line, format!("'{op}' takes two arguments")));
            }
            let (a, b) = (term(&items[1], at)?, term(&items[2], at)?);
            // x op c, or c op x (flipped)
            let (var, value, op) = match (a, b) {
                (Term::Output, _) | (_, Term::Output) => return Ok(()),
                (Term::Input(i), Term::Number(lo, hi)) => (i, (lo, hi), op.as_str()),
                (Term::Number(lo, hi), Term::Input(i)) => (
                    i,
                    (lo, hi),
                    match op.as_str() {
                        "<=" => ">=",
                        "<" => ">",
                        ">=" => "<=",
                        ">" => "<",
                        other => other,
                    },
                ),
                (Term::Input(_), Term::Input(_)) => {
                    return Err(err(*line, "a constraint between two inputs is not a box".into()))
                }
                (Term::Number(..), Term::Number(..)) => {
                    return Err(err(*line, "a constraint between two numbers has no variable".into()))
                }
            };
            // value = (a float ≤ the decimal, a float ≥ it)
            let bound = match op {
                "<=" | "<" => (var, None, Some(value.1), *line),
                ">=" | ">" => (var, Some(value.0), None, *line),
                _ => (var, Some(value.0), Some(value.1), *line),
            };
            out.push(bound);
            Ok(())
        }
        other => Err(err(*line, format!("unsupported operator '{other}' in an input constraint"))),
    }
}

enum Term {
    Input(usize),
    Output,
    /// A decimal as (a float ≤ it, a float ≥ it).
    Number(f64, f64),
}

fn term(e: &Expr, at: &str) -> Result<Term> {
    let Expr::Atom(text, line) = e else {
        return Err(InputError::parse(format!("{at}:{}", e.line()), "expected a variable or a number".to_string()));
    };
    if text.starts_with("X_") || text.starts_with("Y_") {
        return Ok(input_index(text, at, *line)?.map_or(Term::Output, Term::Input));
    }
    let (lo, hi) = parse_decimal(text).ok_or_else(|| {
        InputError::parse(format!("{at}:{line}"), format!("'{text}' is neither a variable nor a finite number"))
    })?;
    Ok(Term::Number(lo, hi))
}

/// A finite decimal as (a float ≤ it, a float ≥ it): the nearest float when it is exact,
/// else its two neighbours.
fn parse_decimal(text: &str) -> Option<(f64, f64)> {
    if !text.bytes().all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'-' | b'+' | b'e' | b'E')) {
        return None;
    }
    let v: f64 = text.parse().ok()?;
    if !v.is_finite() {
        return None;
    }
    if is_exact(text, v) {
        Some((v, v))
    } else {
        Some((v.next_down(), v.next_up()))
    }
}

/// Whether the decimal `text` equals the float `v` exactly: both written as normalised
/// scientific digits (Rust prints a float's exact expansion at a large precision).
fn is_exact(text: &str, v: f64) -> bool {
    fn normalise(text: &str) -> Option<(bool, String, i64)> {
        let (neg, body) = match text.as_bytes().first()? {
            b'-' => (true, &text[1..]),
            b'+' => (false, &text[1..]),
            _ => (false, text),
        };
        let (mantissa, exp) = match body.find(['e', 'E']) {
            Some(k) => (&body[..k], body[k + 1..].parse::<i64>().ok()?),
            None => (body, 0),
        };
        let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        let digits: String = int.chars().chain(frac.chars()).collect();
        let lead = digits.bytes().take_while(|&b| b == b'0').count();
        let trimmed = digits[lead..].trim_end_matches('0');
        if trimmed.is_empty() {
            return Some((false, String::new(), 0));
        }
        // value = 0.digits × 10^(int.len() + exp); the first non-zero digit's exponent:
        let exponent = int.len() as i64 + exp - lead as i64 - 1;
        Some((neg, trimmed.to_string(), exponent))
    }
    let exact = format!("{v:.800e}");
    match (normalise(text), normalise(&exact)) {
        (Some(a), Some(b)) => a == b,
        _ => false,
    }
}

/// Splits `text` into s-expressions (`;` starts a comment to the end of the line).
fn parse_exprs(text: &str, at: &str) -> Result<Vec<Expr>> {
    let mut stack: Vec<(Vec<Expr>, usize)> = Vec::new();
    let mut top = Vec::new();
    let mut line = 1;
    let mut chars = text.char_indices().peekable();
    while let Some((start, ch)) = chars.next() {
        match ch {
            '\n' => line += 1,
            ';' => {
                while let Some(&(_, c)) = chars.peek() {
                    if c == '\n' {
                        break;
                    }
                    chars.next();
                }
            }
            '(' => stack.push((Vec::new(), line)),
            ')' => {
                let (items, opened) = stack
                    .pop()
                    .ok_or_else(|| InputError::parse(format!("{at}:{line}"), "')' without a matching '('"))?;
                let e = Expr::List(items, opened);
                match stack.last_mut() {
                    Some((parent, _)) => parent.push(e),
                    None => top.push(e),
                }
            }
            c if c.is_whitespace() => {}
            _ => {
                let mut end = start + ch.len_utf8();
                while let Some(&(k, c)) = chars.peek() {
                    if c.is_whitespace() || c == '(' || c == ')' || c == ';' {
                        break;
                    }
                    end = k + c.len_utf8();
                    chars.next();
                }
                let atom = Expr::Atom(text[start..end].to_string(), line);
                match stack.last_mut() {
                    Some((parent, _)) => parent.push(atom),
                    None => top.push(atom),
                }
            }
        }
    }
    if let Some((_, opened)) = stack.last() {
        return Err(InputError::parse(format!("{at}:{opened}"), "'(' is never closed"));
    }
    Ok(top)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPEC: &str = "; a property\n(declare-const X_0 Real)\n(declare-const X_1 Real)\n\
        (declare-const Y_0 Real)\n(assert (<= X_0 0.5))\n(assert (>= X_0 -0.5))\n\
        (assert (and (>= X_1 1e-1) (>= 2 X_1)))\n(assert (or (and (>= Y_0 3.0))))\n";

    #[test]
    fn reads_the_box() {
        let b = parse_vnnlib(SPEC, "p.vnnlib").unwrap();
        // X_1 ≥ 0.1 (not a float: widened down), X_1 ≤ 2 written with the constant first
        assert_eq!(b.lower()[0], -0.5);
        assert_eq!(b.upper()[0], 0.5);
        assert!(b.lower()[1] < 0.1 && b.lower()[1] == 0.1f64.next_down());
        assert_eq!(b.upper()[1], 2.0);
        // (<= 2 X_1) is a lower bound: X_1 then has none above
        let e = parse_vnnlib(&SPEC.replace("(>= 2 X_1)", "(<= 2 X_1)"), "p").unwrap_err();
        assert!(e.to_string().contains("X_1 has no upper bound"), "{e}");
    }

    #[test]
    fn single_disjunct_is_a_box() {
        let text = "(declare-const X_0 Real)\n(assert (or (and (<= X_0 1) (>= X_0 0))))";
        let b = parse_vnnlib(text, "p").unwrap();
        assert_eq!((b.lower()[0], b.upper()[0]), (0.0, 1.0));
    }

    #[test]
    fn errors_name_the_line_and_problem() {
        let cases = [
            ("(declare-const X_0 Real)\n(assert (or (<= X_0 1) (>= X_0 2)))", "p:2", "disjunction of 2"),
            ("(declare-const X_0 Real)\n(assert (<= X_0 1)", "p:2", "never closed"),
            ("(declare-const X_0 Real)\n(assert (<= X_0 1)))", "p:2", "without a matching"),
            ("(declare-const X_0 Real)\n(assert (<= X_0 one))", "p:2", "'one'"),
            ("(declare-const X_0 Real)\n(assert (<= X_0 1))", "X_0 has no lower bound", ""),
            ("(declare-const X_0 Real)\n\n(assert (<= X_1 1))", "p:3", "X_1 is not declared"),
            ("(declare-const X_0 Real)\n(assert (<= X_0 X_0))", "p:2", "two inputs"),
            ("(declare-const X_0 Real)\n(assert (>= X_0 2))\n(assert (<= X_0 1))", "empty box", ""),
            ("(declare-const Z Real)", "p:1", "X_<i>"),
            ("(declare-const X_0 Real)\n(assert (distinct X_0 1))", "p:2", "unsupported operator"),
        ];
        for (text, a, b) in cases {
            let e = parse_vnnlib(text, "p").unwrap_err().to_string();
            assert!(e.contains(a) && e.contains(b), "{text}: {e}");
        }
    }

    #[test]
    fn exact_decimals_stay_and_others_widen() {
        assert_eq!(parse_decimal("0.5"), Some((0.5, 0.5)));
        assert_eq!(parse_decimal("-12.25e2"), Some((-1225.0, -1225.0)));
        assert_eq!(parse_decimal("+3"), Some((3.0, 3.0)));
        let (lo, hi) = parse_decimal("0.1").unwrap();
        assert!(lo < hi && lo == 0.1f64.next_down() && hi == 0.1f64.next_up());
        assert_eq!(parse_decimal("1e400"), None);
        assert_eq!(parse_decimal("nan"), None);
    }
}
