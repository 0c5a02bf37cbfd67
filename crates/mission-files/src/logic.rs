//! Logic conditions (helm.md §12; MOOS-IvP `lib_logic` LogicCondition / ParseNode / LogicUtils).
//!
//! Grammar as the C++ parser accepts it: an expression is split at the **leftmost** operator
//! found at parenthesis depth 0, checking at each position ` OR ` / ` AND` (case-insensitive),
//! `==`, `=`, `!=`, `>=`, `<=`, `>`, `<`; redundant outer parentheses are removed first; a leading
//! `!` before a fully parenthesized expression is a negation; both operands of `and`/`or` must be
//! parenthesized (or `!(...)`). A relation is `VARIABLE REL RIGHT`, RIGHT being `$(VAR)`, a
//! number or a literal (optionally double-quoted).
//!
//! Evaluation ([`LogicCondition::eval`]) over any [`VarLookup`]: a relation with an unknown
//! variable is false (even `!=`); number/number compares numerically, string/string exactly (or
//! lexicographically), `==` on strings is the `:`-component match; mixed types need the string to
//! be a number.
//!
//! Deviations: a relation whose operand is itself a relation (`A = B = C`, `(A=1) = B`) is a
//! syntax error here (the C++ parser accepts it and the condition is always false); the variable
//! name inside `$( NAME )` is trimmed (C++ keeps the blanks and so never finds the variable).

use std::collections::{BTreeMap, HashMap};
use std::fmt;

pub use crate::mbutils::{atof, is_number};
use crate::mbutils::{is_quoted, parse_string, strip_blank_ends, strip_quotes};

/// A comparison operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Relation {
    /// `=`: exact equality.
    Eq,
    /// `==`: equality, for strings the `:`-component match.
    FieldEq,
    /// `!=`
    Ne,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
}

impl Relation {
    /// The relation as written in a condition.
    pub fn as_str(self) -> &'static str {
        match self {
            Relation::Eq => "=",
            Relation::FieldEq => "==",
            Relation::Ne => "!=",
            Relation::Lt => "<",
            Relation::Le => "<=",
            Relation::Gt => ">",
            Relation::Ge => ">=",
        }
    }
}

/// The right side of a relation.
#[derive(Debug, Clone, PartialEq)]
pub enum Operand {
    /// `$(NAME)`: the value of another variable.
    Var(String),
    /// A number (as written, and its value).
    Number {
        /// The number as written.
        raw: String,
        /// Its value.
        value: f64,
    },
    /// Anything else, as written (surrounding quotes are kept here and removed when compared).
    Literal(String),
}

/// A parsed condition.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// `!A`.
    Not(Box<Expr>),
    /// `A and B` (also `&&`).
    And(Box<Expr>, Box<Expr>),
    /// `A or B` (also `||`).
    Or(Box<Expr>, Box<Expr>),
    /// `VAR REL RIGHT`.
    Rel {
        /// The variable on the left.
        var: String,
        /// The relation.
        rel: Relation,
        /// The right side.
        right: Operand,
    },
}

/// A variable value as the helm's InfoBuffer holds it: the crate's one [`Value`](crate::Value).
pub use crate::value::Value;

/// Where condition variables get their values (the helm's InfoBuffer).
pub trait VarLookup {
    /// The current value, or `None` if the variable was never posted.
    fn value(&self, name: &str) -> Option<Value>;
}

impl VarLookup for HashMap<String, Value> {
    fn value(&self, name: &str) -> Option<Value> {
        self.get(name).cloned()
    }
}

impl VarLookup for BTreeMap<String, Value> {
    fn value(&self, name: &str) -> Option<Value> {
        self.get(name).cloned()
    }
}

impl<F: Fn(&str) -> Option<Value>> VarLookup for F {
    fn value(&self, name: &str) -> Option<Value> {
        self(name)
    }
}

/// Why a condition did not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct ConditionError {
    /// What is wrong.
    pub message: String,
    /// Byte offset in the condition text of the offending part (best effort).
    pub offset: usize,
}

/// A logic condition: its text and its parsed form.
#[derive(Debug, Clone, PartialEq)]
pub struct LogicCondition {
    raw: String,
    expr: Expr,
}

impl fmt::Display for LogicCondition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.raw)
    }
}

impl LogicCondition {
    /// Parse a behavior condition (`==` allowed).
    pub fn parse(text: &str) -> Result<Self, ConditionError> {
        Self::parse_with(text, true)
    }

    /// Parse; `allow_double_equals = false` is the mode-declaration rule (the C++ parser applies
    /// it to the top-level relation only, and so do we).
    pub fn parse_with(text: &str, allow_double_equals: bool) -> Result<Self, ConditionError> {
        let tree = build(text, allow_double_equals, text)?;
        let expr = check(&tree, text)?;
        Ok(LogicCondition { raw: text.to_string(), expr })
    }

    /// The condition as written.
    pub fn raw(&self) -> &str {
        &self.raw
    }

    /// The parsed form.
    pub fn expr(&self) -> &Expr {
        &self.expr
    }

    /// Every variable the condition reads (left sides and `$(VAR)` right sides), first use order.
    pub fn var_names(&self) -> Vec<String> {
        let mut out = Vec::new();
        collect_vars(&self.expr, &mut out);
        out
    }

    /// Evaluate against current variable values.
    pub fn eval(&self, vars: &dyn VarLookup) -> bool {
        eval(&self.expr, vars)
    }
}

fn collect_vars(e: &Expr, out: &mut Vec<String>) {
    let mut push = |s: &String| {
        if !out.contains(s) {
            out.push(s.clone());
        }
    };
    match e {
        Expr::Not(a) => collect_vars(a, out),
        Expr::And(a, b) | Expr::Or(a, b) => {
            collect_vars(a, out);
            collect_vars(b, out);
        }
        Expr::Rel { var, right, .. } => {
            push(var);
            if let Operand::Var(v) = right {
                push(v);
            }
        }
    }
}

// ---- parsing (ParseNode::recursiveParse + recursiveSyntaxCheck) ----

enum Tree {
    Leaf(String),
    Not(Box<Tree>),
    Bin(String, Box<Tree>, Box<Tree>),
}

fn err(msg: impl Into<String>, part: &str, whole: &str) -> ConditionError {
    let p = part.trim();
    let offset = if p.is_empty() { 0 } else { whole.find(p).unwrap_or(0) };
    ConditionError { message: msg.into(), offset }
}

fn build(raw: &str, allow_dbl: bool, whole: &str) -> Result<Tree, ConditionError> {
    let sv = parse_relation(raw);
    match sv.len() {
        2 => Ok(Tree::Not(Box::new(build(&sv[1], true, whole)?))),
        3 => {
            let rel = sv[0].as_str();
            if rel == "and" || rel == "or" {
                for side in [&sv[1], &sv[2]] {
                    if !global_parens(side) && !global_not_parens(side) {
                        return Err(err(
                            format!(
                                "operand of '{rel}' must be in parentheses: '{}'",
                                strip_blank_ends(side)
                            ),
                            side,
                            whole,
                        ));
                    }
                }
            }
            if rel == "==" && !allow_dbl {
                return Err(err("'==' is not allowed here (use '=')", "==", whole));
            }
            let l = build(&sv[1], true, whole)?;
            let r = build(&sv[2], true, whole)?;
            Ok(Tree::Bin(rel.to_string(), Box::new(l), Box::new(r)))
        }
        _ => Ok(Tree::Leaf(raw.to_string())),
    }
}

fn rel_of(s: &str) -> Option<Relation> {
    Some(match s {
        "=" => Relation::Eq,
        "==" => Relation::FieldEq,
        "!=" => Relation::Ne,
        "<" => Relation::Lt,
        "<=" => Relation::Le,
        ">" => Relation::Gt,
        ">=" => Relation::Ge,
        _ => return None,
    })
}

/// Syntax check of a (sub)expression in condition position (root, `!` operand, `and`/`or`
/// operand). Relation operands are checked in place.
fn check(t: &Tree, whole: &str) -> Result<Expr, ConditionError> {
    match t {
        Tree::Leaf(raw) => {
            let shown = strip_blank_ends(raw);
            if shown.is_empty() {
                Err(err("empty condition", "", whole))
            } else if !legal_parens(&shown) {
                Err(err(format!("unbalanced parentheses in '{shown}'"), raw, whole))
            } else {
                Err(err(
                    format!("'{shown}' is not a condition (expected VAR op VALUE)"),
                    raw,
                    whole,
                ))
            }
        }
        Tree::Not(c) => Ok(Expr::Not(Box::new(check(c, whole)?))),
        Tree::Bin(rel, l, r) => {
            if rel == "and" || rel == "or" {
                let a = Box::new(check(l, whole)?);
                let b = Box::new(check(r, whole)?);
                return Ok(if rel == "and" { Expr::And(a, b) } else { Expr::Or(a, b) });
            }
            let Some(relation) = rel_of(rel) else {
                return Err(err(format!("unknown operator '{rel}'"), rel, whole));
            };
            let var = match &**l {
                Tree::Leaf(s) if is_valid_variable(s) => strip_blank_ends(s),
                Tree::Leaf(s) => {
                    return Err(err(
                        format!("'{}' is not a valid variable name", strip_blank_ends(s)),
                        s,
                        whole,
                    ))
                }
                // Deviation: C++ accepts a relation or negation here; the condition is then
                // always false.
                _ => {
                    return Err(err(
                        format!("the left side of '{rel}' must be a variable name"),
                        rel,
                        whole,
                    ))
                }
            };
            let right = match &**r {
                Tree::Leaf(s) => right_operand(s).ok_or_else(|| {
                    err(
                        format!(
                            "'{}' is not a valid value (a number, a literal or $(VAR))",
                            strip_blank_ends(s)
                        ),
                        s,
                        whole,
                    )
                })?,
                _ => {
                    return Err(err(
                        format!(
                            "a relation cannot be the right side of '{rel}' (missing parentheses?)"
                        ),
                        rel,
                        whole,
                    ))
                }
            };
            Ok(Expr::Rel { var, rel: relation, right })
        }
    }
}

fn right_operand(raw: &str) -> Option<Operand> {
    if is_valid_right_variable(raw) {
        let s = strip_blank_ends(raw);
        // Deviation: the name is trimmed.
        let name = strip_blank_ends(&s[2..s.len() - 1]);
        return Some(Operand::Var(name));
    }
    let s = strip_blank_ends(raw);
    if is_number(&s) {
        return Some(Operand::Number { value: atof(&s), raw: s });
    }
    if is_valid_literal(raw) {
        return Some(Operand::Literal(s));
    }
    None
}

/// LogicUtils parseRelation: `[]` (atom), `["not", rest]` or `[op, left, right]`.
fn parse_relation(gstr: &str) -> Vec<String> {
    let mut g = gstr.replace('\t', " ");
    g = g.replace(')', ") ");
    g = g.replace('(', " (");
    g = g.replace("$ (", "$(");
    g = strip_blank_ends(&g);
    if !legal_parens(&g) {
        return Vec::new();
    }
    let g = prune_parens(&g);
    let b = g.as_bytes();
    if b.first() == Some(&b'!') && global_parens(&g[1..]) {
        return vec!["not".to_string(), g[1..].to_string()];
    }
    let len = b.len();
    let mut depth: i64 = 0;
    for i in 0..len {
        if b[i] == b'(' {
            depth += 1;
        }
        if b[i] == b')' {
            depth -= 1;
        }
        if depth != 0 {
            continue;
        }
        let at = |k: usize, pat: &[u8]| b.get(k..k + pat.len()) == Some(pat);
        let at_nocase = |k: usize, pat: &[u8]| {
            b.get(k..k + pat.len()).is_some_and(|s| s.eq_ignore_ascii_case(pat))
        };
        let (op, skip): (&str, usize) = if len - i >= 3 && i != 0 && at_nocase(i - 1, b" OR ") {
            ("or", 2)
        } else if len - i >= 4 && i != 0 && at_nocase(i - 1, b" AND") {
            ("and", 3)
        } else if at(i, b"==") {
            ("==", 2)
        } else if at(i, b"=") {
            ("=", 1)
        } else if at(i, b"!=") {
            ("!=", 2)
        } else if at(i, b">=") {
            (">=", 2)
        } else if at(i, b"<=") {
            ("<=", 2)
        } else if at(i, b">") {
            (">", 1)
        } else if at(i, b"<") {
            ("<", 1)
        } else {
            continue;
        };
        let left = strip_blank_ends(&g[..i]);
        let right = strip_blank_ends(&g[i + skip..]);
        return vec![op.to_string(), left, right];
    }
    Vec::new()
}

fn prune_parens(s: &str) -> String {
    let mut g = strip_blank_ends(s);
    while global_parens(&g) {
        // As in LogicUtils: drop the last and the first character of the unstripped string.
        let mut chars: Vec<char> = g.chars().collect();
        chars.pop();
        if !chars.is_empty() {
            chars.remove(0);
        }
        g = chars.into_iter().collect();
    }
    g
}

fn legal_parens(s: &str) -> bool {
    let mut depth: i64 = 0;
    for c in s.bytes() {
        if c == b'(' {
            depth += 1;
        }
        if c == b')' {
            depth -= 1;
        }
        if depth < 0 {
            return false;
        }
    }
    depth == 0
}

fn global_parens(s: &str) -> bool {
    let s = strip_blank_ends(s);
    if !legal_parens(&s) || s.len() < 2 {
        return false;
    }
    if !s.starts_with('(') || !s.ends_with(')') {
        return false;
    }
    legal_parens(&s[1..s.len() - 1])
}

fn global_not_parens(s: &str) -> bool {
    let s = strip_blank_ends(s);
    s.len() >= 3 && s.starts_with('!') && global_parens(&s[1..])
}

const BAD_CHARS: &[u8] = b"\"><=!)(";

fn is_valid_variable(s: &str) -> bool {
    let s = strip_blank_ends(s);
    !s.is_empty()
        && !s.bytes().any(|c| BAD_CHARS.contains(&c))
        && !s.eq_ignore_ascii_case("or")
        && !s.eq_ignore_ascii_case("and")
}

fn is_valid_literal(s: &str) -> bool {
    let mut s = strip_blank_ends(s);
    if s.is_empty() {
        return false;
    }
    if s.len() == 1 {
        return !BAD_CHARS.contains(&s.as_bytes()[0]);
    }
    if s.eq_ignore_ascii_case("or") || s.eq_ignore_ascii_case("and") {
        return false;
    }
    if s.starts_with('"') && s.ends_with('"') {
        s = s[1..s.len() - 1].to_string();
    }
    !s.bytes().any(|c| BAD_CHARS.contains(&c))
}

fn is_valid_right_variable(s: &str) -> bool {
    let s = strip_blank_ends(s);
    s.len() >= 3
        && s.starts_with('$')
        && global_parens(&s[1..])
        && is_valid_variable(&s[2..s.len() - 1])
}

/// LogicUtils strFieldMatch (`:`-separated component match), including its index stepping.
pub fn str_field_match(s1: &str, s2: &str) -> bool {
    if !s1.contains(s2) && !s2.contains(s1) {
        return false;
    }
    let v1: Vec<String> = parse_string(s1, ':').iter().map(|s| strip_blank_ends(s)).collect();
    let v2: Vec<String> = parse_string(s2, ':').iter().map(|s| strip_blank_ends(s)).collect();
    if v1.is_empty() || v2.is_empty() {
        return false;
    }
    let (short, long) = if v1.len() < v2.len() { (&v1, &v2) } else { (&v2, &v1) };
    let mut j = 0usize;
    while j < long.len() {
        if short[0] == long[j] {
            let mut possible = true;
            for (i, s) in short.iter().enumerate().skip(1) {
                j = j.saturating_add(i);
                if j >= long.len() || *s != long[j] {
                    possible = false;
                }
            }
            if possible {
                return true;
            }
        }
        j = j.saturating_add(1);
    }
    false
}

fn eval(e: &Expr, vars: &dyn VarLookup) -> bool {
    match e {
        Expr::Not(a) => !eval(a, vars),
        Expr::And(a, b) => {
            let x = eval(a, vars);
            let y = eval(b, vars);
            x && y
        }
        Expr::Or(a, b) => {
            let x = eval(a, vars);
            let y = eval(b, vars);
            x || y
        }
        Expr::Rel { var, rel, right } => {
            let Some(left) = vars.value(var) else {
                return false;
            };
            let right = match right {
                Operand::Literal(s) => Value::Str(s.clone()),
                Operand::Number { value, .. } => Value::Num(*value),
                Operand::Var(v) => match vars.value(v) {
                    Some(x) => x,
                    None => return false,
                },
            };
            match (left, right) {
                (Value::Str(l), Value::Str(r)) => eval_str(*rel, &l, &r),
                (Value::Num(l), Value::Num(r)) => eval_num(*rel, l, r),
                (Value::Str(l), Value::Num(r)) => {
                    let l = if is_quoted(&l) { strip_quotes(&l) } else { l };
                    is_number(&l) && eval_num(*rel, atof(&l), r)
                }
                (Value::Num(l), Value::Str(r)) => {
                    let r = if is_quoted(&r) { strip_quotes(&r) } else { r };
                    is_number(&r) && eval_num(*rel, l, atof(&r))
                }
            }
        }
    }
}

fn eval_str(rel: Relation, l: &str, r: &str) -> bool {
    let l = if is_quoted(l) { strip_quotes(l) } else { l.to_string() };
    let r = if is_quoted(r) { strip_quotes(r) } else { r.to_string() };
    match rel {
        Relation::Eq => l == r,
        Relation::FieldEq => str_field_match(&l, &r),
        Relation::Ne => l != r,
        Relation::Lt => l < r,
        Relation::Le => l <= r,
        Relation::Gt => l > r,
        Relation::Ge => l >= r,
    }
}

fn eval_num(rel: Relation, l: f64, r: f64) -> bool {
    match rel {
        Relation::Eq | Relation::FieldEq => l == r,
        Relation::Ne => l != r,
        Relation::Lt => l < r,
        Relation::Le => l <= r,
        Relation::Gt => l > r,
        Relation::Ge => l >= r,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vars(pairs: &[(&str, Value)]) -> HashMap<String, Value> {
        pairs.iter().map(|(k, v)| (k.to_string(), v.clone())).collect()
    }

    #[test]
    fn parse_shapes() {
        let c = LogicCondition::parse("DEPLOY = true").unwrap();
        assert_eq!(
            c.expr(),
            &Expr::Rel {
                var: "DEPLOY".into(),
                rel: Relation::Eq,
                right: Operand::Literal("true".into())
            }
        );
        let c = LogicCondition::parse("(A=1) and !(B<2.5)").unwrap();
        assert!(matches!(c.expr(), Expr::And(_, b) if matches!(**b, Expr::Not(_))));
        assert_eq!(c.var_names(), ["A", "B"]);
        let c = LogicCondition::parse("((X >= $(Y)))").unwrap();
        assert!(
            matches!(c.expr(), Expr::Rel { right: Operand::Var(v), rel: Relation::Ge, .. } if v == "Y")
        );
        assert!(LogicCondition::parse("A=1 and B=2").is_err());
        assert!(LogicCondition::parse("A").is_err());
        assert!(LogicCondition::parse("(A=1").is_err());
        assert!(LogicCondition::parse("MODE==X").is_ok());
        assert!(LogicCondition::parse_with("MODE==X", false).is_err());
        assert!(LogicCondition::parse("A = B = C").is_err());
        assert!(LogicCondition::parse("\"A\" = 1").is_err());
    }

    #[test]
    fn evaluation() {
        let v = vars(&[
            ("MODE", Value::Str("ACTIVE:SURVEYING".into())),
            ("N", Value::Num(3.0)),
            ("S", Value::Str("4".into())),
        ]);
        let t = |s: &str| LogicCondition::parse(s).unwrap().eval(&v);
        assert!(t("MODE == SURVEYING"));
        assert!(t("MODE == ACTIVE"));
        assert!(!t("MODE = SURVEYING"));
        assert!(t("MODE != ACTIVE"));
        assert!(t("N < 4"));
        assert!(t("N < $(S)"));
        assert!(t("S > 3.5"));
        assert!(!t("UNKNOWN != 1"));
        assert!(t("(N=3) or (UNKNOWN=1)"));
        assert!(!t("(N=3) and (UNKNOWN=1)"));
        assert!(t("!(N=4)"));
        assert!(t("MODE = \"ACTIVE:SURVEYING\""));
    }

    #[test]
    fn field_match() {
        assert!(str_field_match("alpha:bravo:charlie", "charlie"));
        assert!(str_field_match("alpha", "alpha:bravo"));
        assert!(str_field_match("alpha:bravo", "alpha:bravo:charlie"));
        assert!(!str_field_match("pha:bra", "alpha:bravo:charlie"));
        assert!(!str_field_match("x", "y"));
    }

    #[test]
    fn numbers() {
        assert!(is_number("-3.5") && is_number("+2") && is_number(" 7 "));
        assert!(!is_number("1e3") && !is_number("3-") && !is_number("."));
        assert_eq!(atof("12abc"), 12.0);
        assert_eq!(atof("abc"), 0.0);
        assert_eq!(atof("-.5"), -0.5);
    }
}
