//! A small formula language for benchmark definitions, evaluated in `f64`.
//!
//! Grammar (lowest to highest precedence):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := atom ('^' unary)?          // right-associative; binds tighter than unary minus
//! atom    := number | variable | function '(' expr ')' | '(' expr ')'
//! ```
//!
//! So `2^3^2` = 2^9 = 512, `-x^2` = -(x^2), and `x^-4` = x^(-4). Functions: `sin cos tan exp
//! log sqrt asinh abs` (`log` is the natural logarithm) and `sum_inv(x)`, the harmonic number
//! 1 + 1/2 + ... + 1/n with n = x rounded to the nearest integer (0 for n = 0, NaN for n < 0).
//! Variables are bound to indices when parsing, so evaluation takes a plain slice of values.

use std::fmt;

use super::error::ParseError;

/// A built-in function.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Func {
    Sin,
    Cos,
    Tan,
    Exp,
    Log,
    Sqrt,
    Asinh,
    SumInv,
    /// `abs`: simplified models print the machine's protected `log|x|` and `sqrt|x|` with it.
    Abs,
}

impl Func {
    /// All functions, in the order they are documented.
    pub const ALL: [Func; 9] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Exp,
        Func::Log,
        Func::Sqrt,
        Func::Asinh,
        Func::SumInv,
        Func::Abs,
    ];

    /// The name used in formulas.
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Log => "log",
            Func::Sqrt => "sqrt",
            Func::Asinh => "asinh",
            Func::SumInv => "sum_inv",
            Func::Abs => "abs",
        }
    }

    /// Looks a function up by its formula name.
    pub fn from_name(name: &str) -> Option<Func> {
        Func::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Applies the function.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Log => x.ln(),
            Func::Sqrt => x.sqrt(),
            Func::Asinh => x.asinh(),
            Func::SumInv => sum_inv(x),
            Func::Abs => x.abs(),
        }
    }
}

/// The harmonic number H(n) = 1 + 1/2 + ... + 1/n, n = `x` rounded to the nearest integer.
///
/// H(0) = 0; negative or non-finite `x` gives NaN. Summed left to right for n up to 10^7, by the
/// asymptotic expansion beyond (so it never takes long).
pub fn sum_inv(x: f64) -> f64 {
    if !x.is_finite() {
        return if x == f64::INFINITY { f64::INFINITY } else { f64::NAN };
    }
    let n = x.round();
    if n < 0.0 {
        return f64::NAN;
    }
    if n <= 1e7 {
        let n = n as u64;
        let mut s = 0.0;
        for k in 1..=n {
            s += 1.0 / k as f64;
        }
        s
    } else {
        const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;
        n.ln() + EULER_GAMMA + 1.0 / (2.0 * n) - 1.0 / (12.0 * n * n)
    }
}

/// A binary operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

impl BinOp {
    fn symbol(self) -> &'static str {
        match self {
            BinOp::Add => "+",
            BinOp::Sub => "-",
            BinOp::Mul => "*",
            BinOp::Div => "/",
            BinOp::Pow => "^",
        }
    }
}

/// A node of a parsed formula.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    Const(f64),
    /// Index into the variable list given to [`Expr::parse`].
    Var(usize),
    Neg(Box<Node>),
    Bin(BinOp, Box<Node>, Box<Node>),
    Call(Func, Box<Node>),
}

impl Node {
    fn eval(&self, values: &[f64]) -> f64 {
        match self {
            Node::Const(c) => *c,
            Node::Var(i) => values[*i],
            Node::Neg(a) => -a.eval(values),
            Node::Bin(op, a, b) => {
                let (a, b) = (a.eval(values), b.eval(values));
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                    BinOp::Pow => a.powf(b),
                }
            }
            Node::Call(f, a) => f.apply(a.eval(values)),
        }
    }
}

/// A parsed formula with its variables bound to positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    source: String,
    variables: Vec<String>,
    root: Node,
}

impl Expr {
    /// Parses `source`; variable names are resolved against `variables`, whose order is the
    /// order of the values passed to [`Expr::eval`].
    pub fn parse<S: AsRef<str>>(source: &str, variables: &[S]) -> Result<Expr, ParseError> {
        let variables: Vec<String> = variables.iter().map(|v| v.as_ref().to_string()).collect();
        let tokens = tokenize(source)?;
        let mut p = Parser { src: source, tokens: &tokens, pos: 0, variables: &variables };
        let root = p.expr()?;
        if let Some(t) = p.peek() {
            return Err(p.error_at(t.pos, format!("unexpected {}", t.kind.describe())));
        }
        Ok(Expr { source: source.to_string(), variables, root })
    }

    /// Evaluates the formula; `values[i]` is the value of `variables()[i]`.
    ///
    /// # Panics
    /// If `values` is shorter than [`Expr::variables`].
    pub fn eval(&self, values: &[f64]) -> f64 {
        assert!(
            values.len() >= self.variables.len(),
            "Expr::eval: {} values given for {} variables",
            values.len(),
            self.variables.len()
        );
        self.root.eval(values)
    }

    /// The formula text as given.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The variable names, in value order.
    pub fn variables(&self) -> &[String] {
        &self.variables
    }

    /// The syntax tree.
    pub fn root(&self) -> &Node {
        &self.root
    }
}

/// Fully parenthesised form, which parses back to the same tree.
impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn go(n: &Node, vars: &[String], f: &mut fmt::Formatter<'_>) -> fmt::Result {
            match n {
                Node::Const(c) if *c < 0.0 || (*c == 0.0 && c.is_sign_negative()) => {
                    write!(f, "(-{:?})", -c)
                }
                Node::Const(c) => write!(f, "{c:?}"),
                Node::Var(i) => write!(f, "{}", vars[*i]),
                Node::Neg(a) => {
                    write!(f, "(-")?;
                    go(a, vars, f)?;
                    write!(f, ")")
                }
                Node::Bin(op, a, b) => {
                    write!(f, "(")?;
                    go(a, vars, f)?;
                    write!(f, " {} ", op.symbol())?;
                    go(b, vars, f)?;
                    write!(f, ")")
                }
                Node::Call(func, a) => {
                    write!(f, "{}(", func.name())?;
                    go(a, vars, f)?;
                    write!(f, ")")
                }
            }
        }
        go(&self.root, &self.variables, f)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Kind {
    Num(f64),
    Ident(String),
    Op(char),
    LParen,
    RParen,
}

impl Kind {
    fn describe(&self) -> String {
        match self {
            Kind::Num(n) => format!("number {n}"),
            Kind::Ident(s) => format!("name '{s}'"),
            Kind::Op(c) => format!("'{c}'"),
            Kind::LParen => "'('".into(),
            Kind::RParen => "')'".into(),
        }
    }
}

#[derive(Debug, Clone)]
struct Token {
    kind: Kind,
    /// 1-based character position.
    pos: usize,
}

fn err(src: &str, position: usize, message: impl Into<String>) -> ParseError {
    ParseError { formula: src.to_string(), position, message: message.into() }
}

fn tokenize(src: &str) -> Result<Vec<Token>, ParseError> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let pos = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit()
            || (c == '.' && chars.get(i + 1).is_some_and(|d| d.is_ascii_digit()))
        {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            // Exponent only if followed by digits (optionally signed).
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    while j < chars.len() && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                    i = j;
                }
            }
            let text: String = chars[start..i].iter().collect();
            let value: f64 =
                text.parse().map_err(|_| err(src, pos, format!("malformed number '{text}'")))?;
            out.push(Token { kind: Kind::Num(value), pos });
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push(Token { kind: Kind::Ident(chars[start..i].iter().collect()), pos });
        } else {
            let kind = match c {
                '+' | '-' | '*' | '/' | '^' => Kind::Op(c),
                '(' => Kind::LParen,
                ')' => Kind::RParen,
                _ => return Err(err(src, pos, format!("unexpected character '{c}'"))),
            };
            out.push(Token { kind, pos });
            i += 1;
        }
    }
    Ok(out)
}

struct Parser<'a> {
    src: &'a str,
    tokens: &'a [Token],
    pos: usize,
    variables: &'a [String],
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<&'a Token> {
        self.tokens.get(self.pos)
    }

    fn end_pos(&self) -> usize {
        self.src.chars().count() + 1
    }

    fn error_at(&self, position: usize, message: impl Into<String>) -> ParseError {
        err(self.src, position, message)
    }

    fn peek_op(&self, ops: &[char]) -> Option<char> {
        match self.peek() {
            Some(Token { kind: Kind::Op(c), .. }) if ops.contains(c) => Some(*c),
            _ => None,
        }
    }

    fn expr(&mut self) -> Result<Node, ParseError> {
        let mut lhs = self.term()?;
        while let Some(op) = self.peek_op(&['+', '-']) {
            self.pos += 1;
            let rhs = self.term()?;
            let op = if op == '+' { BinOp::Add } else { BinOp::Sub };
            lhs = Node::Bin(op, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    fn term(&mut self) -> Result<Node, ParseError> {
        let mut lhs = self.unary()?;
        while let Some(op) = self.peek_op(&['*', '/']) {
            self.pos += 1;
            let rhs = self.unary()?;
            let op = if op == '*' { BinOp::Mul } else { BinOp::Div };
            lhs = Node::Bin(op, Box::new(lhs), Box::new(rhs));
        }
        Ok(lhs)
    }

    fn unary(&mut self) -> Result<Node, ParseError> {
        match self.peek_op(&['-', '+']) {
            Some('-') => {
                self.pos += 1;
                Ok(Node::Neg(Box::new(self.unary()?)))
            }
            Some(_) => {
                self.pos += 1;
                self.unary()
            }
            None => self.power(),
        }
    }

    fn power(&mut self) -> Result<Node, ParseError> {
        let base = self.atom()?;
        if self.peek_op(&['^']).is_some() {
            self.pos += 1;
            let exponent = self.unary()?;
            return Ok(Node::Bin(BinOp::Pow, Box::new(base), Box::new(exponent)));
        }
        Ok(base)
    }

    fn expect_rparen(&mut self, open_pos: usize) -> Result<(), ParseError> {
        match self.peek() {
            Some(Token { kind: Kind::RParen, .. }) => {
                self.pos += 1;
                Ok(())
            }
            Some(t) => Err(self.error_at(
                t.pos,
                format!(
                    "expected ')' to close '(' at position {open_pos}, found {}",
                    t.kind.describe()
                ),
            )),
            None => Err(self.error_at(
                self.end_pos(),
                format!("missing ')' to close '(' at position {open_pos}"),
            )),
        }
    }

    fn atom(&mut self) -> Result<Node, ParseError> {
        let Some(tok) = self.peek() else {
            return Err(self.error_at(
                self.end_pos(),
                "unexpected end of formula, expected a number, variable, function or '('",
            ));
        };
        self.pos += 1;
        match &tok.kind {
            Kind::Num(v) => Ok(Node::Const(*v)),
            Kind::LParen => {
                let inner = self.expr()?;
                self.expect_rparen(tok.pos)?;
                Ok(inner)
            }
            Kind::Ident(name) => {
                if let Some(Token { kind: Kind::LParen, pos: open }) = self.peek() {
                    let open = *open;
                    let Some(func) = Func::from_name(name) else {
                        let known: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
                        return Err(self.error_at(
                            tok.pos,
                            format!("unknown function '{name}' (known: {})", known.join(", ")),
                        ));
                    };
                    self.pos += 1;
                    let arg = self.expr()?;
                    self.expect_rparen(open)?;
                    return Ok(Node::Call(func, Box::new(arg)));
                }
                if let Some(i) = self.variables.iter().position(|v| v == name) {
                    return Ok(Node::Var(i));
                }
                if Func::from_name(name).is_some() {
                    return Err(self.error_at(
                        tok.pos,
                        format!("function '{name}' needs an argument in parentheses"),
                    ));
                }
                let vars = if self.variables.is_empty() {
                    "none".to_string()
                } else {
                    self.variables.join(", ")
                };
                Err(self
                    .error_at(tok.pos, format!("unknown variable '{name}' (variables: {vars})")))
            }
            other => Err(self.error_at(
                tok.pos,
                format!(
                    "unexpected {}, expected a number, variable, function or '('",
                    other.describe()
                ),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(src: &str, vars: &[&str], vals: &[f64]) -> f64 {
        Expr::parse(src, vars).unwrap().eval(vals)
    }

    #[test]
    fn precedence() {
        assert_eq!(ev("2^3^2", &[], &[]), 512.0);
        assert_eq!(ev("-x^2", &["x"], &[3.0]), -9.0);
        assert_eq!(ev("x^-2", &["x"], &[2.0]), 0.25);
        assert_eq!(ev("1 - 2 - 3", &[], &[]), -4.0);
        assert_eq!(ev("8 / 4 / 2", &[], &[]), 1.0);
        assert_eq!(ev("2 + 3 * 4", &[], &[]), 14.0);
        assert_eq!(ev("(2 + 3) * 4", &[], &[]), 20.0);
    }

    #[test]
    fn display_round_trips() {
        let vars = ["x", "y"];
        let e = Expr::parse("-x^2 + 3*y^-1 - sin(x)/2^3^2 - -1.5e-3", &vars).unwrap();
        let again = Expr::parse(&e.to_string(), &vars).unwrap();
        assert_eq!(e.root(), again.root());
    }
}
