//! The lexer of `.inb` files.
//!
//! Comments run from `#` or `//` to the end of the line, or between `/*` and `*/`. Newlines
//! end statements (so does `;`), except inside `(…)` and `[…]`. Numbers are always `f64`.
//! After the word `rhai`, the next `{ … }` at the same bracket depth is taken verbatim as one
//! [`Tok::Raw`] token (braces, strings and comments of the Rhai code are respected).

use scene::Span;

/// A token kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tok {
    /// A name or keyword.
    Ident,
    /// A number.
    Num(f64),
    /// A string literal in double quotes (the span includes the quotes).
    Str,
    /// Verbatim Rhai code (the span excludes the braces).
    Raw,
    /// End of a line outside brackets.
    Newline,
    /// `;`
    Semi,
    /// `(`
    LParen,
    /// `)`
    RParen,
    /// `[`
    LBracket,
    /// `]`
    RBracket,
    /// `{`
    LBrace,
    /// `}`
    RBrace,
    /// `,`
    Comma,
    /// `.`
    Dot,
    /// `..`
    DotDot,
    /// `:`
    Colon,
    /// `?`
    Question,
    /// `@`
    At,
    /// `=`
    Assign,
    /// `+=`
    PlusAssign,
    /// `-=`
    MinusAssign,
    /// `*=`
    StarAssign,
    /// `/=`
    SlashAssign,
    /// `==`
    EqEq,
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
    /// `+`
    Plus,
    /// `-`
    Minus,
    /// `*`
    Star,
    /// `/`
    Slash,
    /// `%`
    Percent,
    /// `^`
    Caret,
    /// `!`
    Bang,
    /// `&&`
    AndAnd,
    /// `||`
    OrOr,
    /// End of input.
    Eof,
}

/// A token and its place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Token {
    /// The kind.
    pub tok: Tok,
    /// Where.
    pub span: Span,
}

/// A lexical error.
#[derive(Clone, Debug, PartialEq)]
pub struct LexError {
    /// What is wrong.
    pub message: String,
    /// Where.
    pub span: Span,
}

/// Splits `src` (file number `file`) into tokens; errors do not stop the lexer.
pub fn lex(src: &str, file: u32) -> (Vec<Token>, Vec<LexError>) {
    let b = src.as_bytes();
    let n = b.len();
    let mut toks = Vec::with_capacity(n / 3);
    let mut errs = Vec::new();
    let mut i = 0usize;
    let mut depth = 0i32; // ( and [
    let mut raw_pending = false;
    let mut raw_depth = 0i32;
    let sp = |a: usize, z: usize| Span::new(file, a as u32, z as u32);
    while i < n {
        let c = b[i];
        let start = i;
        match c {
            b' ' | b'\t' | b'\r' => i += 1,
            b'\n' => {
                if depth <= 0 {
                    toks.push(Token { tok: Tok::Newline, span: sp(i, i + 1) });
                }
                i += 1;
            }
            b'#' => {
                while i < n && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if i + 1 < n && b[i + 1] == b'/' => {
                while i < n && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if i + 1 < n && b[i + 1] == b'*' => {
                i += 2;
                loop {
                    if i + 1 >= n {
                        errs.push(LexError {
                            message: "unterminated comment `/*`".into(),
                            span: sp(start, start + 2),
                        });
                        i = n;
                        break;
                    }
                    if b[i] == b'*' && b[i + 1] == b'/' {
                        i += 2;
                        break;
                    }
                    i += 1;
                }
            }
            b'0'..=b'9' => i = lex_number(src, i, file, &mut toks, &mut errs),
            b'.' if i + 1 < n && b[i + 1].is_ascii_digit() && !prev_is_value(&toks) => {
                i = lex_number(src, i, file, &mut toks, &mut errs)
            }
            b'"' => {
                i += 1;
                let mut ok = false;
                while i < n {
                    match b[i] {
                        b'\\' => i += 2,
                        b'"' => {
                            i += 1;
                            ok = true;
                            break;
                        }
                        b'\n' => break,
                        _ => i += 1,
                    }
                }
                let i2 = i.min(n);
                if ok {
                    toks.push(Token { tok: Tok::Str, span: sp(start, i2) });
                } else {
                    errs.push(LexError {
                        message: "unterminated string".into(),
                        span: sp(start, i2),
                    });
                }
                i = i2;
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                i += 1;
                while i < n && IDENT_CONTINUE[b[i] as usize] {
                    i += 1;
                }
                toks.push(Token { tok: Tok::Ident, span: sp(start, i) });
                if &src[start..i] == "rhai" {
                    raw_pending = true;
                    raw_depth = depth;
                }
            }
            b'{' if raw_pending && depth == raw_depth => {
                raw_pending = false;
                match scan_raw(b, i + 1) {
                    Some(end) => {
                        toks.push(Token { tok: Tok::LBrace, span: sp(i, i + 1) });
                        toks.push(Token { tok: Tok::Raw, span: sp(i + 1, end) });
                        toks.push(Token { tok: Tok::RBrace, span: sp(end, end + 1) });
                        i = end + 1;
                    }
                    None => {
                        errs.push(LexError {
                            message: "this Rhai block is never closed with `}`".into(),
                            span: sp(i, i + 1),
                        });
                        i = n;
                    }
                }
            }
            _ => {
                let two = if i + 1 < n { Some(b[i + 1]) } else { None };
                let (tok, len) = match (c, two) {
                    (b'.', Some(b'.')) => (Tok::DotDot, 2),
                    (b'=', Some(b'=')) => (Tok::EqEq, 2),
                    (b'!', Some(b'=')) => (Tok::Ne, 2),
                    (b'<', Some(b'=')) => (Tok::Le, 2),
                    (b'>', Some(b'=')) => (Tok::Ge, 2),
                    (b'+', Some(b'=')) => (Tok::PlusAssign, 2),
                    (b'-', Some(b'=')) => (Tok::MinusAssign, 2),
                    (b'*', Some(b'=')) => (Tok::StarAssign, 2),
                    (b'/', Some(b'=')) => (Tok::SlashAssign, 2),
                    (b'&', Some(b'&')) => (Tok::AndAnd, 2),
                    (b'|', Some(b'|')) => (Tok::OrOr, 2),
                    (b';', _) => (Tok::Semi, 1),
                    (b'(', _) => (Tok::LParen, 1),
                    (b')', _) => (Tok::RParen, 1),
                    (b'[', _) => (Tok::LBracket, 1),
                    (b']', _) => (Tok::RBracket, 1),
                    (b'{', _) => (Tok::LBrace, 1),
                    (b'}', _) => (Tok::RBrace, 1),
                    (b',', _) => (Tok::Comma, 1),
                    (b'.', _) => (Tok::Dot, 1),
                    (b':', _) => (Tok::Colon, 1),
                    (b'?', _) => (Tok::Question, 1),
                    (b'@', _) => (Tok::At, 1),
                    (b'=', _) => (Tok::Assign, 1),
                    (b'<', _) => (Tok::Lt, 1),
                    (b'>', _) => (Tok::Gt, 1),
                    (b'+', _) => (Tok::Plus, 1),
                    (b'-', _) => (Tok::Minus, 1),
                    (b'*', _) => (Tok::Star, 1),
                    (b'/', _) => (Tok::Slash, 1),
                    (b'%', _) => (Tok::Percent, 1),
                    (b'^', _) => (Tok::Caret, 1),
                    (b'!', _) => (Tok::Bang, 1),
                    _ => {
                        // Skip a whole UTF-8 character.
                        let ch = src[i..].chars().next().map_or(1, char::len_utf8);
                        errs.push(LexError {
                            message: format!("unexpected character `{}`", &src[i..i + ch]),
                            span: sp(i, i + ch),
                        });
                        i += ch;
                        continue;
                    }
                };
                match tok {
                    Tok::LParen | Tok::LBracket => depth += 1,
                    Tok::RParen | Tok::RBracket => depth -= 1,
                    _ => {}
                }
                toks.push(Token { tok, span: sp(i, i + len) });
                i += len;
            }
        }
    }
    toks.push(Token { tok: Tok::Eof, span: sp(n, n) });
    (toks, errs)
}

/// Bytes that continue an identifier: ASCII letters, digits and `_`.
static IDENT_CONTINUE: [bool; 256] = {
    let mut t = [false; 256];
    let mut c = 0;
    while c < 256 {
        let b = c as u8;
        t[c] = b.is_ascii_alphanumeric() || b == b'_';
        c += 1;
    }
    t
};

fn prev_is_value(toks: &[Token]) -> bool {
    matches!(toks.last().map(|t| t.tok), Some(Tok::Ident | Tok::RParen | Tok::RBracket))
}

fn lex_number(
    src: &str,
    start: usize,
    file: u32,
    toks: &mut Vec<Token>,
    errs: &mut Vec<LexError>,
) -> usize {
    let b = src.as_bytes();
    let n = b.len();
    let mut i = start;
    while i < n && b[i].is_ascii_digit() {
        i += 1;
    }
    if i < n && b[i] == b'.' && i + 1 < n && b[i + 1].is_ascii_digit() {
        i += 1;
        while i < n && b[i].is_ascii_digit() {
            i += 1;
        }
    } else if i < n
        && b[i] == b'.'
        && !(i + 1 < n && (b[i + 1] == b'.' || b[i + 1].is_ascii_alphabetic() || b[i + 1] == b'_'))
    {
        // `1.` is a number too.
        i += 1;
    }
    if i < n && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < n && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if j < n && b[j].is_ascii_digit() {
            while j < n && b[j].is_ascii_digit() {
                j += 1;
            }
            i = j;
        }
    }
    let span = Span::new(file, start as u32, i as u32);
    let text = &src.as_bytes()[start..i];
    if text.len() <= 15 && text.iter().all(u8::is_ascii_digit) {
        // A whole number below 10¹⁵ is exact in f64: the same value `parse` gives, faster.
        let v = text.iter().fold(0u64, |acc, d| acc * 10 + u64::from(d - b'0'));
        toks.push(Token { tok: Tok::Num(v as f64), span });
    } else {
        match src[start..i].parse::<f64>() {
            Ok(v) => toks.push(Token { tok: Tok::Num(v), span }),
            Err(_) => errs
                .push(LexError { message: format!("`{}` is not a number", &src[start..i]), span }),
        }
    }
    // A number glued to letters (`12abc`) is a mistake worth naming.
    if i < n && (b[i].is_ascii_alphabetic() || b[i] == b'_') {
        let mut j = i;
        while j < n && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
            j += 1;
        }
        errs.push(LexError {
            message: format!("`{}` is not a number or a name", &src[start..j]),
            span: Span::new(file, start as u32, j as u32),
        });
        return j;
    }
    i
}

/// Finds the `}` closing a Rhai block whose body starts at `i`; returns its index.
fn scan_raw(b: &[u8], mut i: usize) -> Option<usize> {
    let n = b.len();
    let mut depth = 0usize;
    while i < n {
        match b[i] {
            b'{' => depth += 1,
            b'}' => {
                if depth == 0 {
                    return Some(i);
                }
                depth -= 1;
            }
            q @ (b'"' | b'\'' | b'`') => {
                i += 1;
                while i < n && b[i] != q {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
            }
            b'/' if i + 1 < n && b[i + 1] == b'/' => {
                while i < n && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if i + 1 < n && b[i + 1] == b'*' => {
                i += 2;
                while i + 1 < n && !(b[i] == b'*' && b[i + 1] == b'/') {
                    i += 1;
                }
                i += 1;
            }
            _ => {}
        }
        i += 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(s: &str) -> Vec<Tok> {
        let (t, e) = lex(s, 0);
        assert!(e.is_empty(), "{e:?}");
        t.into_iter().map(|t| t.tok).collect()
    }

    #[test]
    fn lexer_ranges_and_numbers() {
        assert_eq!(kinds("1..240"), vec![Tok::Num(1.0), Tok::DotDot, Tok::Num(240.0), Tok::Eof]);
        assert_eq!(kinds("2.5e-1 .5"), vec![Tok::Num(0.25), Tok::Num(0.5), Tok::Eof]);
        assert_eq!(kinds("a.tx"), vec![Tok::Ident, Tok::Dot, Tok::Ident, Tok::Eof]);
    }

    #[test]
    fn lexer_numbers_equal_the_standard_parse() {
        let texts = [
            "0",
            "7",
            "007",
            "123456789012345",
            "1234567890123456",
            "99999999999999999999",
            "9007199254740993",
            "1.",
            "1.5",
            "0.1",
            "3e2",
            "12E-3",
            "4.5e+7",
            "1e400",
        ];
        for t in texts {
            let (toks, errs) = lex(t, 0);
            assert!(errs.is_empty(), "{t}: {errs:?}");
            let want: f64 = t.parse().unwrap();
            assert_eq!(toks[0].tok, Tok::Num(want), "{t}");
            assert_eq!((toks[0].span.start, toks[0].span.end), (0, t.len() as u32), "{t}");
        }
    }

    #[test]
    fn lexer_newlines_inside_parens_are_skipped() {
        assert_eq!(
            kinds("f(1,\n2)\n"),
            vec![
                Tok::Ident,
                Tok::LParen,
                Tok::Num(1.0),
                Tok::Comma,
                Tok::Num(2.0),
                Tok::RParen,
                Tok::Newline,
                Tok::Eof
            ]
        );
        assert_eq!(
            kinds("# c\n// d\n/* e \n */x"),
            vec![Tok::Newline, Tok::Newline, Tok::Ident, Tok::Eof]
        );
    }

    #[test]
    fn lexer_takes_rhai_blocks_verbatim() {
        let src = "expr e rhai (in: a.tx; out: b.ty) { let s = \"}\"; if x { y } }\nz";
        let (t, e) = lex(src, 0);
        assert!(e.is_empty());
        let raw = t.iter().find(|t| t.tok == Tok::Raw).unwrap();
        assert_eq!(
            &src[raw.span.start as usize..raw.span.end as usize],
            " let s = \"}\"; if x { y } "
        );
    }

    #[test]
    fn lexer_reports_bad_characters_and_goes_on() {
        let (t, e) = lex("a $ b \"open", 0);
        assert_eq!(e.len(), 2);
        assert_eq!(t.iter().filter(|t| t.tok == Tok::Ident).count(), 2);
    }
}
